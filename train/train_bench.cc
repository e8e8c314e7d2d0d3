// p4d bench train: one training step split into backbone and point head, against a matmul of the head's FLOPs.
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/error.h"
#include "train/policy_internal.h"
#include "train/train.h"
#include "train/train_internal.h"

namespace p4d {

void TrainBenchOptions::Check() const {
  CheckFields(*this, "TrainBenchOptions");
  const int num_heads = PolicyConfig{}.num_heads;  // the benchmarked policy's
  const std::string rule = "must be divisible by the policy's num_heads = " + std::to_string(num_heads);
  CheckOption(hidden_dim % num_heads == 0, "TrainBenchOptions", "hidden_dim", hidden_dim, rule.c_str());
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

TrainBenchResult RunTrainBenchmark(const TrainBenchOptions& options) {
  options.Check();
  torch::set_num_threads(options.threads);
  const int B = options.batch_size, H = options.horizon, N = options.num_points, d = options.hidden_dim, D = 3;
  PolicyConfig config;
  config.cameras = {"camera"};
  config.proprio_dim = 8;
  config.action_dim = 8;
  config.horizon = H;
  config.hidden_dim = d;
  Policy policy = BuildPolicy(config, options.seed);
  std::vector<torch::Tensor> parameters;
  for (const at::Tensor& p : policy.training.parameters(true)) parameters.push_back(p);
  torch::optim::AdamW optimizer(parameters, torch::optim::AdamWOptions(1e-4));

  torch::manual_seed(options.seed + 1);
  const torch::Tensor images = torch::randint(0, 256, {B, 1, 3, config.image_height, config.image_width}).to(torch::kUInt8);
  const torch::Tensor proprio = torch::randn({B, 8}), actions = torch::randn({B, H, 8});
  const torch::Tensor points = torch::randn({B, N, D}) * 0.2, targets = torch::randn({B, H, N, D});
  const torch::Tensor mask = torch::ones({B, H, N});

  std::vector<double> backbone_ms, head_ms, step_ms;
  for (int r = 0; r < options.repetitions + 1; ++r) {  // the first repetition warms up and is not counted
    optimizer.zero_grad();
    const auto t0 = Clock::now();
    auto encoded = policy.backbone.run_method("encode", images, proprio).toTuple();
    const torch::Tensor z = encoded->elements()[0].toTensor(), context = encoded->elements()[1].toTensor();
    const torch::Tensor action_loss =
        (policy.backbone.run_method("actions_normalized", z).toTensor() - actions).abs().mean();
    const auto t1 = Clock::now();
    const torch::Tensor z_head = z.detach().requires_grad_(), context_head = context.detach().requires_grad_();
    const torch::Tensor predicted = policy.point_head.forward({points, z_head, context_head}).toTensor();
    const torch::Tensor point_loss = MaskedL1(predicted, targets, mask);
    point_loss.backward();
    const auto t2 = Clock::now();
    torch::autograd::backward({action_loss, z}, {torch::ones({}), z_head.grad()});
    const auto t3 = Clock::now();
    optimizer.step();
    const auto t4 = Clock::now();
    if (r == 0) continue;
    backbone_ms.push_back(Ms(t0, t1) + Ms(t2, t3));
    head_ms.push_back(Ms(t1, t2));
    step_ms.push_back(Ms(t0, t4));
  }
  TrainBenchResult result;
  result.backbone_ms = Median(backbone_ms);
  result.head_ms = Median(head_ms);
  result.step_ms = Median(step_ms);
  result.head_share = result.head_ms / result.step_ms;
  const double macs = static_cast<double>(B) * N * (D * d + static_cast<double>(d) * d) +  // point MLP
                      static_cast<double>(B) * H * d * d + static_cast<double>(B) * N * d * d +  // fusion layer 1
                      static_cast<double>(B) * H * N * d * d +                                   // fusion layer 2
                      static_cast<double>(B) * H * N * d * D;                                    // fusion layer 3
  result.head_gflop = 3 * 2 * macs / 1e9;
  // One matmul [M, d] x [d, d] of the same FLOPs.
  const int64_t rows = std::max<int64_t>(1, static_cast<int64_t>(result.head_gflop * 1e9 / (2.0 * d * d)));
  const torch::Tensor a = torch::randn({rows, d}), w = torch::randn({d, d});
  std::vector<double> matmul_ms;
  {
    torch::NoGradGuard no_grad;
    for (int r = 0; r < options.repetitions + 1; ++r) {
      const auto t0 = Clock::now();
      const torch::Tensor c = torch::matmul(a, w);
      const auto t1 = Clock::now();
      if (r > 0) matmul_ms.push_back(Ms(t0, t1));
    }
  }
  result.matmul_ms = Median(matmul_ms);
  result.head_to_matmul = result.head_ms / result.matmul_ms;

  if (!options.sources.empty()) {
    WindowOptions window_options;
    window_options.num_points = N;
    window_options.horizon = H;
    int count = 0;
    double seconds = 0;
    for (const WindowSource& source : options.sources) {  // one by one: episodes may have other cameras
      const WindowDataset dataset = WindowDataset::Load({source}, window_options, nullptr);
      Window window;
      const auto t0 = Clock::now();
      for (int pass = 0; pass < 3; ++pass) {
        for (int i = 0; i < dataset.size(); ++i, ++count) dataset.Get(i, &window);
      }
      seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    result.windows_per_s = count / seconds;
  }
  return result;
}

}  // namespace p4d
