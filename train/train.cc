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
#include "core/options_json.h"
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

}  // namespace

void to_json(nlohmann::json& json, const TrainOptions& options) {
  json = nlohmann::json::object();
  AddOptionsJson(options, &json);
  AddOptionsJson(options.windows, &json, kWindowKeyPrefix);
}

namespace {
nlohmann::json NullIfNan(double value) { return std::isnan(value) ? nlohmann::json(nullptr) : nlohmann::json(value); }
}  // namespace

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
          {"first_zero_point_loss", s.first_zero_point_loss},
          {"last_zero_point_loss", s.last_zero_point_loss},
          {"final_train_point_loss", s.final_train_point_loss},
          {"final_train_zero_point_loss", s.final_train_zero_point_loss},
          {"validation_episodes", s.validation_episodes},
          {"validation_windows", s.validation_windows},
          {"validation_action_loss", NullIfNan(s.validation_action_loss)},
          {"validation_point_loss", NullIfNan(s.validation_point_loss)},
          {"validation_zero_point_loss", NullIfNan(s.validation_zero_point_loss)},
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

Predictions Predict(const Policy& policy, const Batch& batch) {
  torch::jit::Module backbone = policy.backbone;
  auto encoded = backbone.run_method("encode", batch.images, batch.proprio).toTuple();
  const torch::Tensor z = encoded->elements()[0].toTensor(), context = encoded->elements()[1].toTensor();
  Predictions predictions;
  predictions.actions = backbone.run_method("actions_normalized", z).toTensor();
  if (policy.has_head()) {
    torch::jit::Module head = policy.point_head;
    predictions.displacements = head.forward({batch.points, z, context}).toTensor();
  }
  return predictions;
}

Losses Forward(const Policy& policy, const Batch& batch, double point_loss_weight) {
  const Predictions predictions = Predict(policy, batch);
  Losses losses;
  losses.action = MaskedL1(predictions.actions, batch.actions, batch.action_mask);
  losses.point = policy.has_head() ? MaskedL1(predictions.displacements, batch.targets, batch.target_mask)
                                   : torch::zeros({});
  losses.total = losses.action + point_loss_weight * losses.point;
  {
    torch::NoGradGuard no_grad;
    losses.zero_point = MaskedL1(torch::zeros_like(batch.targets), batch.targets, batch.target_mask);
  }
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

// The columns of a loss row (losses.csv after the step, losses.pt): NaN where a step has no validation.
enum LossColumn { kTotal, kAction, kPoint, kZeroPoint, kValAction, kValPoint, kValZeroPoint, kLossColumns };
using LossRow = std::array<double, kLossColumns>;
constexpr const char* kLossColumnNames[kLossColumns] = {"total",      "action",    "point",         "zero_point",
                                                         "val_action", "val_point", "val_zero_point"};
constexpr uint64_t kValidationSeedSalt = 0x5A17ull;  // the held-out episodes: a stream of its own from the seed
constexpr int kSummarySteps = 10;                   // steps averaged for the summary's first and last losses

void WriteLossCsv(const std::vector<LossRow>& rows, const std::string& path) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "step";
  for (const char* name : kLossColumnNames) csv << ',' << name;
  csv << '\n';
  for (size_t s = 0; s < rows.size(); ++s) {
    csv << s + 1;
    for (double value : rows[s]) {
      csv << ',';
      if (!std::isnan(value)) csv << value;
    }
    csv << '\n';
  }
  WriteFileAtomically(path, csv.str());
}

struct PlotSeries {
  LossColumn column;
  const char* name;
  cv::Scalar colour;  // BGR
};

void WriteLossPlot(const std::vector<LossRow>& rows, const std::string& path) {
  const int width = 800, height = 480, left = 70, right = 20, top = 20, bottom = 50;
  const PlotSeries series[] = {{kTotal, "total", {0, 0, 0}},
                               {kAction, "action L1", {200, 90, 30}},
                               {kPoint, "point L1", {30, 120, 240}},
                               {kZeroPoint, "zero predictor", {170, 170, 170}},
                               {kValAction, "val action L1", {240, 170, 110}},
                               {kValPoint, "val point L1", {0, 60, 160}}};
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1e30, hi = -1e30;
  for (const LossRow& row : rows) {
    for (const PlotSeries& s : series) {
      if (row[s.column] > 0) {  // false for NaN
        lo = std::min(lo, std::log10(row[s.column]));
        hi = std::max(hi, std::log10(row[s.column]));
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
  int legend_row = 0;
  for (const PlotSeries& s : series) {
    int previous = -1;  // the last step with a value: validation rows are joined across the steps between
    for (int step = 0; step < n; ++step) {
      if (!(rows[step][s.column] > 0)) continue;
      if (previous >= 0) {
        cv::line(image, to_pixel(previous, rows[previous][s.column]), to_pixel(step, rows[step][s.column]), s.colour,
                 2, cv::LINE_AA);
      }
      previous = step;
    }
    if (previous < 0) continue;  // a series without values (no head, no validation) gets no legend line
    cv::putText(image, s.name, {width - right - 150, top + 20 + 20 * legend_row++}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                s.colour, 1, cv::LINE_AA);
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

// The indices of the held-out episodes: round(fraction × E), at most E − 1, drawn by a partial Fisher–Yates shuffle.
std::vector<int> ValidationEpisodeIndices(int num_episodes, double fraction, uint64_t seed) {
  const int count = std::min<int>(num_episodes - 1, static_cast<int>(std::lround(fraction * num_episodes)));
  if (count <= 0) return {};
  std::vector<int> order(num_episodes);
  for (int e = 0; e < num_episodes; ++e) order[e] = e;
  Random random{seed ^ kValidationSeedSalt};
  for (int i = 0; i < count; ++i) std::swap(order[i], order[i + random.Next() % (num_episodes - i)]);
  order.resize(count);
  std::sort(order.begin(), order.end());
  return order;
}

// Up to `limit` window indices of `dataset`, evenly spaced.
std::vector<int> EvenlySpacedWindows(int num_windows, int limit) {
  std::vector<int> windows;
  const int count = std::min(num_windows, limit);
  for (int i = 0; i < count; ++i) windows.push_back(static_cast<int>(static_cast<int64_t>(i) * num_windows / count));
  return windows;
}

// Masked L1 parts over a batch: the sum of the counted absolute errors and their number.
std::pair<double, double> MaskedL1Parts(const torch::Tensor& prediction, const torch::Tensor& target,
                                        const torch::Tensor& mask) {
  const torch::Tensor weight = mask.unsqueeze(-1);
  return {((prediction - target).abs() * weight).sum().item<double>(),
          weight.sum().item<double>() * static_cast<double>(prediction.size(-1))};
}

// One validation pass: action, point and zero-predictor point L1 over `windows` (pooled over their counted values).
std::array<double, 3> Validate(const Policy& policy, const WindowDataset& dataset, const std::vector<int>& windows,
                               const TrainOptions& options) {
  torch::NoGradGuard no_grad;
  std::array<double, 3> sums{0, 0, 0}, counts{0, 0, 0};
  for (size_t begin = 0; begin < windows.size(); begin += options.batch_size) {
    const std::vector<int> indices(windows.begin() + begin,
                                   windows.begin() + std::min(windows.size(), begin + options.batch_size));
    const Batch batch = MakeBatch(dataset, indices, policy, options.point_unit);
    const Predictions predictions = Predict(policy, batch);
    std::array<std::pair<double, double>, 3> parts = {
        MaskedL1Parts(predictions.actions, batch.actions, batch.action_mask),
        policy.has_head() ? MaskedL1Parts(predictions.displacements, batch.targets, batch.target_mask)
                          : std::pair<double, double>{0, 0},
        MaskedL1Parts(torch::zeros_like(batch.targets), batch.targets, batch.target_mask)};
    for (int k = 0; k < 3; ++k) {
      sums[k] += parts[k].first;
      counts[k] += parts[k].second;
    }
  }
  for (int k = 0; k < 3; ++k) sums[k] /= std::max(counts[k], 1.0);
  return sums;
}

// The training and validation datasets: the validation episodes with the training set's cameras.
struct SplitData {
  WindowDataset train, validation;
  std::vector<std::string> validation_episodes;
  std::vector<int> validation_windows;  // evaluated windows of `validation`
};
SplitData LoadSplit(const std::vector<WindowSource>& sources, const TrainOptions& options, Progress* progress) {
  const std::vector<int> held_out =
      ValidationEpisodeIndices(static_cast<int>(sources.size()), options.validation_fraction, options.seed);
  std::vector<WindowSource> train_sources, validation_sources;
  for (size_t e = 0; e < sources.size(); ++e) {
    const bool validation = std::binary_search(held_out.begin(), held_out.end(), static_cast<int>(e));
    (validation ? validation_sources : train_sources).push_back(sources[e]);
  }
  SplitData split;
  split.train = WindowDataset::Load(train_sources, options.windows, progress);
  if (validation_sources.empty()) return split;
  WindowOptions validation_options = options.windows;
  validation_options.cameras = split.train.options().cameras;
  split.validation = WindowDataset::Load(validation_sources, validation_options, progress);
  if (split.validation.action_dim() != split.train.action_dim() ||
      split.validation.proprio_dim() != split.train.proprio_dim()) {
    throw InputError(validation_sources[0].episode, "actions.csv / proprio.csv",
                     "the columns of the training episodes", "other widths");
  }
  for (const WindowSource& s : validation_sources) split.validation_episodes.push_back(s.episode);
  split.validation_windows = EvenlySpacedWindows(split.validation.size(), options.validation_windows);
  return split;
}

// The loss history of a checkpoint (losses.pt, [steps, kLossColumns] float64).
std::vector<LossRow> ReadLossHistory(const std::string& path) {
  torch::Tensor losses;
  torch::load(losses, path);
  if (losses.dim() != 2 || losses.size(1) != kLossColumns) {
    throw InputError(path, "losses", "[steps, " + std::to_string(kLossColumns) + "] (this version's columns)",
                     "another shape (a checkpoint of an earlier version: remove the folder)");
  }
  losses = losses.to(torch::kFloat64).contiguous();
  std::vector<LossRow> history(losses.size(0));
  for (int64_t s = 0; s < losses.size(0); ++s) {
    for (int k = 0; k < kLossColumns; ++k) history[s][k] = losses.data_ptr<double>()[s * kLossColumns + k];
  }
  return history;
}

void SaveLossHistory(const std::vector<LossRow>& history, const std::string& path) {
  torch::Tensor losses = torch::empty({static_cast<int64_t>(history.size()), kLossColumns}, torch::kFloat64);
  for (size_t s = 0; s < history.size(); ++s) {
    for (int k = 0; k < kLossColumns; ++k) losses.data_ptr<double>()[s * kLossColumns + k] = history[s][k];
  }
  torch::save(losses, path);
}

// Loads a checkpoint into the policy and the optimiser, checking that it was written with the same options.
std::vector<LossRow> ResumeFrom(const fs::path& checkpoint, const std::string& options_text, int steps, Policy* policy,
                                torch::optim::AdamW* optimizer) {
  const std::string model_path = (checkpoint / "model.pt").string();
  const torch::jit::Module saved = LoadCheckpointWeights(model_path, policy);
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
  torch::load(*optimizer, (checkpoint / "optimizer.pt").string());
  std::vector<LossRow> history = ReadLossHistory((checkpoint / "losses.pt").string());
  if (static_cast<int>(history.size()) > steps) {
    throw InputError(model_path, "step", "at most --steps = " + std::to_string(steps), std::to_string(history.size()));
  }
  return history;
}

// The summary's loss fields from the whole history.
void SummariseLosses(const std::vector<LossRow>& history, TrainSummary* summary) {
  const int k = std::min<int>(kSummarySteps, static_cast<int>(history.size()));
  for (int i = 0; i < k; ++i) {
    const LossRow &first = history[i], &last = history[history.size() - 1 - i];
    summary->first_action_loss += first[kAction] / k;
    summary->first_point_loss += first[kPoint] / k;
    summary->first_zero_point_loss += first[kZeroPoint] / k;
    summary->last_action_loss += last[kAction] / k;
    summary->last_point_loss += last[kPoint] / k;
    summary->last_zero_point_loss += last[kZeroPoint] / k;
  }
  summary->validation_action_loss = summary->validation_point_loss = summary->validation_zero_point_loss = NAN;
  for (auto row = history.rbegin(); row != history.rend(); ++row) {
    if (std::isnan((*row)[kValAction])) continue;
    summary->validation_action_loss = (*row)[kValAction];
    summary->validation_point_loss = (*row)[kValPoint];
    summary->validation_zero_point_loss = (*row)[kValZeroPoint];
    break;
  }
}

}  // namespace

TrainSummary RunTrain(const std::vector<WindowSource>& sources, const std::string& out_folder,
                      const TrainOptions& options, Progress* progress) {
  options.Check();
  if (options.threads > 0) torch::set_num_threads(options.threads);
  const SplitData data = LoadSplit(sources, options, progress);
  const WindowDataset& dataset = data.train;
  Policy policy = BuildPolicy(ConfigFor(dataset, options), options.seed);
  SetNormalisation(dataset, &policy);

  CreateOutputFolders(out_folder);  // removed if the run fails
  const fs::path folder(out_folder);
  const fs::path checkpoint = folder / "checkpoint", staging = folder / "checkpoint.new", old = folder / "checkpoint.old";
  // An interrupted checkpoint swap leaves checkpoint.old (and maybe checkpoint.new): the old one is complete.
  if (!fs::exists(checkpoint) && fs::exists(old)) fs::rename(old, checkpoint);
  fs::remove_all(staging);
  fs::remove_all(old);

  std::vector<torch::Tensor> parameters;
  for (const at::Tensor& p : policy.training.parameters(true)) parameters.push_back(p);
  torch::optim::AdamW optimizer(
      parameters, torch::optim::AdamWOptions(options.learning_rate).weight_decay(options.weight_decay));

  TrainSummary summary;
  summary.num_episodes = static_cast<int>(dataset.episodes().size());
  summary.num_windows = dataset.size();
  for (const EpisodeWindows& e : dataset.episodes()) summary.distinct_tracks.push_back(e.num_distinct_tracks);
  summary.parameters_backbone = CountParameters(policy.backbone);
  summary.parameters_head = policy.has_head() ? CountParameters(policy.point_head) : 0;
  summary.validation_episodes = data.validation_episodes;
  summary.validation_windows = static_cast<int>(data.validation_windows.size());

  const std::string options_text = ResumeOptions(options).dump();
  std::vector<LossRow> history;
  if (fs::exists(checkpoint)) history = ResumeFrom(checkpoint, options_text, options.steps, &policy, &optimizer);
  summary.start_step = static_cast<int>(history.size());
  policy.training.register_attribute("options_json", c10::StringType::get(), options_text);

  auto save_checkpoint = [&]() {
    fs::create_directories(staging);
    policy.training.save((staging / "model.pt").string());
    torch::save(optimizer, (staging / "optimizer.pt").string());
    SaveLossHistory(history, (staging / "losses.pt").string());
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
    LossRow row;
    row.fill(NAN);
    row[kTotal] = losses.total.item<double>();
    row[kAction] = losses.action.item<double>();
    row[kPoint] = losses.point.item<double>();
    row[kZeroPoint] = losses.zero_point.item<double>();
    if (!std::isfinite(row[kTotal])) {
      throw InternalError("training diverged at step " + std::to_string(step + 1) + " (loss not finite)");
    }
    if (!data.validation_windows.empty() && ((step + 1) % options.validation_every == 0 || step + 1 == options.steps)) {
      const std::array<double, 3> validation = Validate(policy, data.validation, data.validation_windows, options);
      row[kValAction] = validation[0];
      row[kValPoint] = validation[1];
      row[kValZeroPoint] = validation[2];
    }
    history.push_back(row);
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
  SummariseLosses(history, &summary);
  const std::array<double, 3> final_train =
      Validate(policy, dataset, EvenlySpacedWindows(dataset.size(), options.validation_windows), options);
  summary.final_train_point_loss = final_train[1];
  summary.final_train_zero_point_loss = final_train[2];
  return summary;
}

}  // namespace p4d
