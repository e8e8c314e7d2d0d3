#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/test_util.h"
#include "train/test_sources.h"
#include "train/policy_internal.h"
#include "train/train.h"
#include "train/train_internal.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

using testing::PickSource;
using testing::Sample;

// A small architecture, so that the tests run in seconds.
TrainOptions SmallOptions() {
  TrainOptions options;
  options.windows.num_points = 128;
  options.windows.horizon = 8;
  options.windows.hidden_points = HiddenPoints::kCount;
  options.hidden_dim = 64;
  options.batch_size = 8;
  return options;
}

torch::Tensor Grad(const torch::jit::Module& module, const std::string& name) {
  for (const auto& p : module.named_parameters(true)) {
    if (p.name == name) return p.value.grad();
  }
  ADD_FAILURE() << "no parameter " << name;
  return {};
}

double GradNorm(const torch::jit::Module& module, const std::string& name) {
  const torch::Tensor g = Grad(module, name);
  return g.defined() ? g.norm().item<double>() : 0.0;
}

TEST(Policy, ExportedPolicyIsTheBaselineArchitecture) {
  const fs::path out = testing::TempDir();
  TrainOptions options = SmallOptions();
  options.steps = 3;
  options.checkpoint_every = 2;
  const TrainSummary summary = RunTrain({PickSource()}, out.string(), options, nullptr);
  EXPECT_EQ(summary.steps, 3);
  EXPECT_GT(summary.parameters_head, 0);

  // The baseline architecture: the same configuration without the head, with other initial weights.
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options.windows, nullptr);
  TrainOptions baseline_options = options;
  baseline_options.point_head = false;
  Policy baseline = BuildPolicy(ConfigFor(dataset, baseline_options), 99);
  torch::jit::Module exported = torch::jit::load((out / "policy.pt").string());
  EXPECT_EQ(CountParameters(exported), CountParameters(baseline.training));
  EXPECT_EQ(CountParameters(exported), summary.parameters_backbone);

  // Trained weights into the baseline: same outputs as the exported file and as the trained policy's action path.
  CopyState(exported, &baseline.backbone, "policy.pt");
  Policy trained = BuildPolicy(ConfigFor(dataset, options), 5);
  LoadCheckpointWeights((out / "checkpoint" / "model.pt").string(), &trained);
  const Batch batch = MakeBatch(dataset, {0, 17, 40}, trained, options.point_unit);
  torch::NoGradGuard no_grad;
  const torch::Tensor from_file = exported.forward({batch.images, batch.proprio}).toTensor();
  const torch::Tensor from_baseline = baseline.backbone.forward({batch.images, batch.proprio}).toTensor();
  const torch::Tensor from_trained = trained.backbone.forward({batch.images, batch.proprio}).toTensor();
  ASSERT_EQ(from_file.sizes(), (std::vector<int64_t>{3, 8, dataset.action_dim()}));
  EXPECT_TRUE(torch::equal(from_file, from_baseline));
  EXPECT_TRUE(torch::equal(from_file, from_trained));
  // Outputs are in raw action units (denormalised), not all zero.
  EXPECT_GT(from_file.abs().max().item<double>(), 1e-3);
  EXPECT_TRUE(fs::exists(out / "losses.csv"));
  EXPECT_TRUE(fs::exists(out / "losses.png"));
}

TEST(Policy, PointLossAloneReachesTheBackbone) {
  for (const bool expert : {false, true}) {
    TrainOptions options = SmallOptions();
    options.expert = expert;
    const WindowDataset dataset = WindowDataset::Load({PickSource()}, options.windows, nullptr);
    Policy policy = BuildPolicy(ConfigFor(dataset, options), 0);
    SetNormalisation(dataset, &policy);
    const Batch batch = MakeBatch(dataset, {3, 20, 33, 50}, policy, options.point_unit);
    const Losses losses = Forward(policy, batch, 1.0);
    ASSERT_GT(losses.point.item<double>(), 0);
    losses.point.backward();
    EXPECT_GT(GradNorm(policy.backbone, "conv1_w"), 0) << "expert " << expert;
    EXPECT_GT(GradNorm(policy.backbone, "block0.qkv_w"), 0) << "expert " << expert;
    EXPECT_GT(GradNorm(policy.point_head, "pm1_w"), 0);
    EXPECT_EQ(GradNorm(policy.backbone, "act2_w"), 0);  // the action head is not on the point loss's path
  }
}

TEST(Policy, OneBatchOverfitDrivesBothLossesDown) {
  // One window of the pick demo while the arm moves, 16 tracks, a 4-step horizon: small enough to memorise in
  // 400 steps on one core.
  TrainOptions options = SmallOptions();
  options.windows.num_points = 16;
  options.windows.horizon = 4;
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options.windows, nullptr);
  Policy policy = BuildPolicy(ConfigFor(dataset, options), 0);
  SetNormalisation(dataset, &policy);
  const Batch batch = MakeBatch(dataset, {5}, policy, options.point_unit);
  std::vector<torch::Tensor> parameters;
  for (const at::Tensor& p : policy.training.parameters(true)) parameters.push_back(p);
  torch::optim::AdamW optimizer(parameters, torch::optim::AdamWOptions(1e-3).weight_decay(0));
  double first_action = 0, first_point = 0, last_action = 0, last_point = 0;
  for (int step = 0; step < 400; ++step) {
    optimizer.zero_grad();
    const Losses losses = Forward(policy, batch, 1.0);
    losses.total.backward();
    optimizer.step();
    if (step == 0) {
      first_action = losses.action.item<double>();
      first_point = losses.point.item<double>();
    }
    last_action = losses.action.item<double>();
    last_point = losses.point.item<double>();
  }
  EXPECT_LT(last_action, first_action / 10) << first_action << " -> " << last_action;
  EXPECT_LT(last_point, first_point / 10) << first_point << " -> " << last_point;
}

TEST(Policy, CheckpointOfAnotherArchitectureIsInputError) {
  const fs::path dir = testing::TempDir();
  PolicyConfig config;
  config.cameras = {"front"};
  config.action_dim = 4;
  config.hidden_dim = 32;
  Policy small = BuildPolicy(config, 0);
  small.training.save((dir / "small.pt").string());
  config.hidden_dim = 64;
  Policy other = BuildPolicy(config, 0);
  EXPECT_INPUT_ERROR(LoadCheckpointWeights((dir / "small.pt").string(), &other), "config.hidden_dim: expected 64");
  // Same config text but tensors of other shapes (a hand-edited or foreign file): named by tensor.
  EXPECT_INPUT_ERROR(CopyState(small.training, &other.training, "small.pt"), "expected shape [64], found shape [32]");
  std::ofstream(dir / "junk.pt") << "not a checkpoint";
  EXPECT_INPUT_ERROR(LoadCheckpointWeights((dir / "junk.pt").string(), &other), "junk.pt: file");
}

TEST(Policy, StaticTargetsAndOutputsHaveTheDocumentedShapes) {
  PolicyConfig config;
  config.cameras = {"a", "b"};
  config.proprio_dim = 3;
  config.action_dim = 5;
  config.horizon = 4;
  config.hidden_dim = 32;
  Policy policy = BuildPolicy(config, 0);
  const torch::Tensor images = torch::zeros({2, 2, 3, 48, 64}, torch::kUInt8);
  const torch::Tensor proprio = torch::zeros({2, 3});
  auto encoded = policy.backbone.run_method("encode", images, proprio).toTuple();
  const torch::Tensor z = encoded->elements()[0].toTensor(), context = encoded->elements()[1].toTensor();
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{2, 4, 32}));
  // 2 cameras x (4 x 3 cells of a 64 x 48 image after four stride-2 convolutions) + 1 proprio token.
  EXPECT_EQ(context.sizes(), (std::vector<int64_t>{2, 2 * 12 + 1, 32}));
  const torch::Tensor delta = policy.point_head.forward({torch::zeros({2, 10, 3}), z, context}).toTensor();
  EXPECT_EQ(delta.sizes(), (std::vector<int64_t>{2, 4, 10, 3}));
}

TEST(Policy, ExportedPolicyResizesImagesAndNamesItsInputs) {
  PolicyConfig config;
  config.cameras = {"front", "wrist"};
  config.proprio_dim = 3;
  config.action_dim = 5;
  config.hidden_dim = 32;
  Policy policy = BuildPolicy(config, 0);
  EXPECT_EQ(policy.backbone.attr("image_width").toInt(), 64);
  EXPECT_EQ(policy.backbone.attr("image_height").toInt(), 48);
  const c10::List<c10::IValue> cameras = policy.backbone.attr("cameras").toList();
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras.get(1).toStringRef(), "wrist");
  // Twice the size: the box average of each 2 x 2 block, the same as resizing first (cv::INTER_AREA's answer).
  torch::manual_seed(1);
  const torch::Tensor large = torch::randint(0, 256, {2, 2, 3, 96, 128}, torch::kUInt8);
  const torch::Tensor small =
      torch::floor(torch::avg_pool2d(large.reshape({4, 3, 96, 128}).to(torch::kFloat), 2) + 0.5).to(torch::kUInt8).reshape(
          {2, 2, 3, 48, 64});
  const torch::Tensor proprio = torch::zeros({2, 3});
  torch::NoGradGuard no_grad;
  const torch::Tensor from_large = policy.backbone.forward({large, proprio}).toTensor();
  const torch::Tensor from_small = policy.backbone.forward({small, proprio}).toTensor();
  EXPECT_LT((from_large - from_small).abs().max().item<double>(), 1e-5);
  // One camera instead of two, a wrong proprio width: errors naming the expected shape and the cameras.
  try {
    policy.backbone.forward({large.slice(1, 0, 1), proprio});
    ADD_FAILURE() << "one camera accepted";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("expected uint8 [B, 2, 3, h, w] (cameras [front, wrist] in this order), "
                                             "found [2, 1, 3, 96, 128]"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(policy.backbone.forward({small, torch::zeros({2, 4})}), std::exception);
}

TEST(Policy, AblationHeadsStayNonDegenerate) {
  PolicyConfig config;
  config.cameras = {"a"};
  config.action_dim = 2;
  config.horizon = 4;
  config.hidden_dim = 32;
  config.num_points = 10;
  config.point_input = false;  // no P_t: learned per-point embeddings, so points get different predictions
  Policy no_points = BuildPolicy(config, 0);
  const torch::Tensor images = torch::zeros({2, 1, 3, 48, 64}, torch::kUInt8);
  const torch::Tensor proprio = torch::zeros({2, 0});
  torch::NoGradGuard no_grad;
  auto encoded = no_points.backbone.run_method("encode", images, proprio).toTuple();
  const torch::Tensor z = encoded->elements()[0].toTensor(), context = encoded->elements()[1].toTensor();
  const torch::Tensor delta = no_points.point_head.forward({torch::zeros({2, 10, 3}), z, context}).toTensor();
  ASSERT_EQ(delta.sizes(), (std::vector<int64_t>{2, 4, 10, 3}));
  EXPECT_GT(delta.std(2).min().item<double>(), 1e-4);  // spread over points (the zero input gave 4e-8)

  config.point_input = true;
  config.pool_horizon = true;  // goal-only: z mean-pooled over the horizon, one slot
  Policy goal = BuildPolicy(config, 0);
  const torch::Tensor goal_delta = goal.point_head.forward({torch::randn({2, 10, 3}), z, context}).toTensor();
  EXPECT_EQ(goal_delta.sizes(), (std::vector<int64_t>{2, 1, 10, 3}));
}

}  // namespace
}  // namespace p4d
