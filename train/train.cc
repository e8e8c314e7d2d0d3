#include "train/train.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <torch/torch.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/random.h"
#include "train/policy_internal.h"
#include "train/train_internal.h"

namespace p4d {
namespace fs = std::filesystem;

void TrainOptions::Check() const {
  windows.Check();
  CheckFields(*this, "TrainOptions");
  const std::string rule = "must be divisible by num_heads = " + std::to_string(num_heads);
  CheckOption(hidden_dim % num_heads == 0, "TrainOptions", "hidden_dim", hidden_dim, rule.c_str());
}

namespace {

constexpr const char* kWindowKeyPrefix = "window_";

// Writes each field as {name: value}, enums as their choice's name, as annotate/option_flags.h's OptionsJson (which
// belongs to the CLI); a name already in the object gets `clash_prefix`.
struct FieldJsonWriter {
  nlohmann::json* json;
  std::string clash_prefix;

  std::string Key(const char* name) const { return json->contains(name) ? clash_prefix + name : name; }
  template <typename T>
  void operator()(const Field<T>& field) const {
    (*json)[Key(field.name)] = *field.value;
  }
  template <typename E>
  void operator()(const EnumField<E>& field) const {
    (*json)[Key(field.name)] = ChoiceName(field.choices, *field.value);
  }
};

}  // namespace

void to_json(nlohmann::json& json, const TrainOptions& options) {
  json = nlohmann::json::object();
  VisitFields(options, FieldJsonWriter{&json, ""});
  VisitFields(options.windows, FieldJsonWriter{&json, kWindowKeyPrefix});
}

void to_json(nlohmann::json& json, const TrainSummary& s) {
  json = {{"num_episodes", s.num_episodes},
          {"num_windows", s.num_windows},
          {"distinct_tracks", s.distinct_tracks},
          {"start_step", s.start_step},
          {"steps", s.steps},
          {"parameters_backbone", s.parameters_backbone},
          {"parameters_head", s.parameters_head},
          {"first_action_loss", s.first_action_loss},
          {"first_point_loss", s.first_point_loss},
          {"last_action_loss", s.last_action_loss},
          {"last_point_loss", s.last_point_loss},
          {"seconds", s.seconds},
          {"ms_per_step", s.ms_per_step}};
}

Batch MakeBatch(const WindowDataset& dataset, const std::vector<int>& indices, const Policy& policy,
                double point_unit) {
  const WindowOptions& o = dataset.options();
  const int B = static_cast<int>(indices.size()), H = o.horizon, N = o.num_points, D = o.point_dim();
  const int C = dataset.num_cameras(), w = o.image_width, h = o.image_height;
  const int A = dataset.action_dim(), P = dataset.proprio_dim();
  Batch batch;
  batch.images = torch::empty({B, C, 3, h, w}, torch::kUInt8);
  batch.proprio = torch::empty({B, P});
  batch.actions = torch::empty({B, H, A});
  batch.action_mask = torch::empty({B, H});
  batch.points = torch::empty({B, N, D});
  batch.targets = torch::empty({B, H, N, D});
  batch.target_mask = torch::empty({B, H, N});
  Window window;
  for (int b = 0; b < B; ++b) {
    dataset.Get(indices[b], &window);
    std::copy(window.images.begin(), window.images.end(), batch.images[b].data_ptr<uint8_t>());
    std::copy(window.proprio.begin(), window.proprio.end(), batch.proprio[b].data_ptr<float>());
    std::copy(window.actions.begin(), window.actions.end(), batch.actions[b].data_ptr<float>());
    std::copy(window.action_mask.begin(), window.action_mask.end(), batch.action_mask[b].data_ptr<float>());
    std::copy(window.points.begin(), window.points.end(), batch.points[b].data_ptr<float>());
    std::copy(window.targets.begin(), window.targets.end(), batch.targets[b].data_ptr<float>());
    std::copy(window.target_mask.begin(), window.target_mask.end(), batch.target_mask[b].data_ptr<float>());
  }
  torch::NoGradGuard no_grad;
  const torch::jit::Module& backbone = policy.backbone;
  batch.actions = (batch.actions - backbone.attr("action_mean").toTensor()) / backbone.attr("action_std").toTensor();
  batch.targets = batch.targets / point_unit;
  return batch;
}

std::vector<int> BatchIndices(uint64_t seed, int step, int batch_size, int num_windows) {
  Random random{seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(step) + 1};
  std::vector<int> indices(batch_size);
  for (int& i : indices) i = static_cast<int>(random.Next() % static_cast<uint64_t>(num_windows));
  return indices;
}

torch::Tensor MaskedL1(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& mask) {
  const torch::Tensor weight = mask.unsqueeze(-1);
  const double width = static_cast<double>(prediction.size(-1));
  return ((prediction - target).abs() * weight).sum() / (weight.sum() * width).clamp_min(1.0);
}

Losses Forward(const Policy& policy, const Batch& batch, double point_loss_weight) {
  torch::jit::Module backbone = policy.backbone;
  auto encoded = backbone.run_method("encode", batch.images, batch.proprio).toTuple();
  const torch::Tensor z = encoded->elements()[0].toTensor(), context = encoded->elements()[1].toTensor();
  Losses losses;
  losses.action = MaskedL1(backbone.run_method("actions_normalized", z).toTensor(), batch.actions, batch.action_mask);
  if (policy.has_head()) {
    torch::jit::Module head = policy.point_head;
    const torch::Tensor predicted = head.forward({batch.points, z, context}).toTensor();
    losses.point = MaskedL1(predicted, batch.targets, batch.target_mask);
  } else {
    losses.point = torch::zeros({});
  }
  losses.total = losses.action + point_loss_weight * losses.point;
  return losses;
}

// Per-dimension mean and std of actions, proprio (std at least 1e-3) and points.
void SetNormalisation(const WindowDataset& dataset, Policy* policy) {
  torch::NoGradGuard no_grad;
  const int A = dataset.action_dim(), P = dataset.proprio_dim(), D = dataset.options().point_dim();
  std::vector<float> actions, proprio, points;
  for (const EpisodeWindows& e : dataset.episodes()) {
    actions.insert(actions.end(), e.actions.begin(), e.actions.end());
    proprio.insert(proprio.end(), e.proprio.begin(), e.proprio.end());
    points.insert(points.end(), e.points.begin(), e.points.end());
  }
  auto stats = [](std::vector<float>& values, int width, torch::Tensor mean, torch::Tensor std) {
    if (width == 0) return;
    const torch::Tensor t = torch::from_blob(values.data(), {static_cast<int64_t>(values.size()) / width, width});
    mean.copy_(t.mean(0));
    std.copy_(t.std(0, /*unbiased=*/false).clamp_min(1e-3));
  };
  torch::jit::Module backbone = policy->backbone;
  stats(actions, A, backbone.attr("action_mean").toTensor(), backbone.attr("action_std").toTensor());
  stats(proprio, P, backbone.attr("proprio_mean").toTensor(), backbone.attr("proprio_std").toTensor());
  if (policy->has_head()) {
    const torch::Tensor t = torch::from_blob(points.data(), {static_cast<int64_t>(points.size()) / D, D});
    torch::jit::Module head = policy->point_head;
    head.attr("point_mean").toTensor().copy_(t.mean(0));
    head.attr("point_std").toTensor().copy_(t.std(0, /*unbiased=*/false).clamp_min(1e-6));
  }
}

PolicyConfig ConfigFor(const WindowDataset& dataset, const TrainOptions& o) {
  PolicyConfig c;
  c.cameras = dataset.options().cameras;
  c.image_width = o.windows.image_width;
  c.image_height = o.windows.image_height;
  c.proprio_dim = dataset.proprio_dim();
  c.action_dim = dataset.action_dim();
  c.horizon = o.windows.horizon;
  c.hidden_dim = o.hidden_dim;
  c.num_layers = o.num_layers;
  c.num_heads = o.num_heads;
  c.point_dim = o.windows.point_dim();
  c.point_head = o.point_head;
  c.expert = o.expert;
  c.point_input = o.point_input;
  c.num_points = o.windows.num_points;
  c.pool_horizon = o.windows.target == DisplacementTarget::kGoal;
  return c;
}

namespace {

// Rows of losses: [steps, 3] (total, action, point).
void WriteLossCsv(const std::vector<std::array<double, 3>>& rows, const std::string& path) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "step,total,action,point\n";
  for (size_t s = 0; s < rows.size(); ++s) {
    csv << s + 1 << ',' << rows[s][0] << ',' << rows[s][1] << ',' << rows[s][2] << '\n';
  }
  WriteFileAtomically(path, csv.str());
}

void WriteLossPlot(const std::vector<std::array<double, 3>>& rows, const std::string& path) {
  const int width = 800, height = 480, left = 70, right = 20, top = 20, bottom = 50;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e30, hi = -1e30;
  for (const auto& row : rows) {
    for (double v : row) {
      if (v > 0) {
        lo = std::min(lo, std::log10(v));
        hi = std::max(hi, std::log10(v));
      }
    }
  }
  if (lo > hi) lo = hi = 0;
  lo = std::floor(lo);
  hi = std::max(std::ceil(hi), lo + 1);
  const int n = static_cast<int>(rows.size());
  auto to_pixel = [&](int step, double value) {
    const double x = left + (n > 1 ? static_cast<double>(step) / (n - 1) : 0.5) * (width - left - right);
    const double y = top + (hi - std::log10(value)) / (hi - lo) * (height - top - bottom);
    return cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  };
  const cv::Scalar axis(0, 0, 0), grid(220, 220, 220);
  for (int e = static_cast<int>(lo); e <= static_cast<int>(hi); ++e) {
    const int y = to_pixel(0, std::pow(10.0, e)).y;
    cv::line(image, {left, y}, {width - right, y}, grid);
    cv::putText(image, "1e" + std::to_string(e), {8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::rectangle(image, {left, top}, {width - right, height - bottom}, axis);
  cv::putText(image, "step 1", {left, height - bottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  cv::putText(image, "step " + std::to_string(n), {width - right - 80, height - bottom + 20}, cv::FONT_HERSHEY_SIMPLEX,
              0.45, axis, 1, cv::LINE_AA);
  const cv::Scalar colours[3] = {{0, 0, 0}, {200, 90, 30}, {30, 120, 240}};  // BGR: total, action, point
  const char* names[3] = {"total", "action L1", "point L1"};
  for (int k = 0; k < 3; ++k) {
    for (int s = 1; s < n; ++s) {
      if (rows[s - 1][k] > 0 && rows[s][k] > 0) {
        cv::line(image, to_pixel(s - 1, rows[s - 1][k]), to_pixel(s, rows[s][k]), colours[k], 2, cv::LINE_AA);
      }
    }
    cv::putText(image, names[k], {width - right - 140, top + 20 + 20 * k}, cv::FONT_HERSHEY_SIMPLEX, 0.5, colours[k], 1,
                cv::LINE_AA);
  }
  std::vector<uint8_t> png;
  cv::imencode(".png", image, png);
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

// The options a resumed run must share with the run that wrote the checkpoint (steps, checkpoint_every and threads
// may change).
nlohmann::json ResumeOptions(const TrainOptions& options) {
  nlohmann::json json = options;
  json.erase("steps");
  json.erase("checkpoint_every");
  json.erase("threads");
  return json;
}

}  // namespace

TrainSummary RunTrain(const std::vector<WindowSource>& sources, const std::string& out_folder,
                      const TrainOptions& options, Progress* progress) {
  options.Check();
  if (options.threads > 0) torch::set_num_threads(options.threads);
  const WindowDataset dataset = WindowDataset::Load(sources, options.windows, progress);
  Policy policy = BuildPolicy(ConfigFor(dataset, options), options.seed);
  SetNormalisation(dataset, &policy);

  fs::create_directories(out_folder);
  const fs::path folder(out_folder);
  const fs::path checkpoint = folder / "checkpoint", staging = folder / "checkpoint.new", old = folder / "checkpoint.old";
  // An interrupted checkpoint swap leaves checkpoint.old (and maybe checkpoint.new): the old one is complete.
  if (!fs::exists(checkpoint) && fs::exists(old)) fs::rename(old, checkpoint);
  fs::remove_all(staging);
  fs::remove_all(old);

  std::vector<torch::Tensor> parameters = [&] {
    std::vector<torch::Tensor> list;
    for (const at::Tensor& p : policy.training.parameters(true)) list.push_back(p);
    return list;
  }();
  torch::optim::AdamW optimizer(
      parameters, torch::optim::AdamWOptions(options.learning_rate).weight_decay(options.weight_decay));
  std::vector<std::array<double, 3>> history;

  TrainSummary summary;
  summary.num_episodes = static_cast<int>(dataset.episodes().size());
  summary.num_windows = dataset.size();
  for (const EpisodeWindows& e : dataset.episodes()) summary.distinct_tracks.push_back(e.num_distinct_tracks);
  summary.parameters_backbone = CountParameters(policy.backbone);
  summary.parameters_head = policy.has_head() ? CountParameters(policy.point_head) : 0;

  const std::string options_text = ResumeOptions(options).dump();
  if (fs::exists(checkpoint)) {
    const std::string model_path = (checkpoint / "model.pt").string();
    const torch::jit::Module saved = LoadCheckpointWeights(model_path, &policy);
    if (!saved.hasattr("options_json")) throw InputError(model_path, "options_json", "training options", "none");
    const nlohmann::json stored = nlohmann::json::parse(saved.attr("options_json").toStringRef());
    const nlohmann::json current = nlohmann::json::parse(options_text);
    for (const auto& [key, value] : current.items()) {
      if (!stored.contains(key) || stored[key] != value) {
        throw InputError(model_path, "options." + key,
                         value.dump() + " (this run; remove the folder or use the same options)",
                         stored.contains(key) ? stored[key].dump() : "none");
      }
    }
    torch::load(optimizer, (checkpoint / "optimizer.pt").string());
    torch::Tensor losses;
    torch::load(losses, (checkpoint / "losses.pt").string());
    for (int64_t s = 0; s < losses.size(0); ++s) {
      history.push_back({losses[s][0].item<double>(), losses[s][1].item<double>(), losses[s][2].item<double>()});
    }
    summary.start_step = static_cast<int>(history.size());
    if (summary.start_step > options.steps) {
      throw InputError(model_path, "step", "at most --steps = " + std::to_string(options.steps),
                       std::to_string(summary.start_step));
    }
  }
  policy.training.register_attribute("options_json", c10::StringType::get(), options_text);

  auto save_checkpoint = [&]() {
    fs::create_directories(staging);
    policy.training.save((staging / "model.pt").string());
    torch::save(optimizer, (staging / "optimizer.pt").string());
    torch::Tensor losses = torch::empty({static_cast<int64_t>(history.size()), 3}, torch::kFloat64);
    for (size_t s = 0; s < history.size(); ++s) {
      for (int k = 0; k < 3; ++k) losses[s][k] = history[s][k];
    }
    torch::save(losses, (staging / "losses.pt").string());
    if (fs::exists(checkpoint)) fs::rename(checkpoint, old);
    fs::rename(staging, checkpoint);
    fs::remove_all(old);
    WriteLossCsv(history, (folder / "losses.csv").string());
  };

  policy.training.train(true);
  const auto start = std::chrono::steady_clock::now();
  ProgressStart(progress, "train", options.steps - summary.start_step);
  for (int step = summary.start_step; step < options.steps; ++step) {
    const Batch batch = MakeBatch(dataset, BatchIndices(options.seed, step, options.batch_size, dataset.size()),
                                  policy, options.point_unit);
    optimizer.zero_grad();
    const Losses losses = Forward(policy, batch, options.point_loss_weight);
    losses.total.backward();
    torch::nn::utils::clip_grad_norm_(parameters, options.max_grad_norm);
    optimizer.step();
    history.push_back({losses.total.item<double>(), losses.action.item<double>(), losses.point.item<double>()});
    if (!std::isfinite(history.back()[0])) {
      throw InternalError("training diverged at step " + std::to_string(step + 1) + " (loss not finite)");
    }
    if ((step + 1) % options.checkpoint_every == 0 && step + 1 < options.steps) save_checkpoint();
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int run_steps = options.steps - summary.start_step;
  summary.ms_per_step = run_steps > 0 ? 1000.0 * summary.seconds / run_steps : 0;
  summary.steps = static_cast<int>(history.size());
  save_checkpoint();
  WriteLossPlot(history, (folder / "losses.png").string());
  {
    AtomicFile file((folder / "policy.pt").string());
    policy.backbone.save(file.temp_path());
    file.Commit();
  }
  const int k = std::min<int>(10, static_cast<int>(history.size()));
  for (int i = 0; i < k; ++i) {
    summary.first_action_loss += history[i][1] / k;
    summary.first_point_loss += history[i][2] / k;
    summary.last_action_loss += history[history.size() - 1 - i][1] / k;
    summary.last_point_loss += history[history.size() - 1 - i][2] / k;
  }
  return summary;
}

}  // namespace p4d
