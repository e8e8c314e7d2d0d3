// The commands of p4d-train, the program that links libtorch (annotate/commands.h, torch_commands.h): train and
// windows, rollout, and the training step benchmark of `p4d bench train`.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/torch_commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "train/rollout/rollout.h"
#include "train/train.h"
#include "train/windows.h"

namespace p4d::cli {
namespace {
namespace fs = std::filesystem;

// A dataset index written by p4d batch (OUT/index.json): its finished entries' episodes and tracks files.
std::vector<WindowSource> IndexSources(const std::string& path) {
  nlohmann::json index;
  try {
    index = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "index", "a p4d batch index (JSON)", "something else");
  }
  if (!index.contains("entries") || !index["entries"].is_array()) {
    throw InputError(path, "entries", "a p4d batch index's list of entries", "none");
  }
  std::vector<WindowSource> sources;
  for (const nlohmann::json& e : index["entries"]) {
    const std::string status = e.value("status", "");
    if (status != "done" && status != "kept") continue;
    sources.push_back({e.value("episode", ""), (fs::path(path).parent_path() / e.value("tracks", "")).string()});
  }
  if (sources.empty()) throw InputError(path, "entries", "at least one finished entry", "none");
  return sources;
}

bool IsIndex(const std::string& path) { return fs::path(path).filename() == "index.json" && fs::is_regular_file(path); }

// The tracks file of `episode` from --tracks-file: a plain name is inside the episode; a path (with a folder) is
// inside the episode when it exists there, otherwise, with a single episode, a path of its own.
std::string TracksFileOf(const std::string& episode, const std::string& tracks_file, size_t num_episodes) {
  const fs::path inside = fs::path(episode) / tracks_file;
  std::error_code error;
  const bool path_like = fs::path(tracks_file).has_parent_path() || fs::path(tracks_file).is_absolute();
  if (!path_like || fs::exists(inside, error)) return inside.string();  // a plain name: inside the episode only
  if (fs::is_regular_file(tracks_file, error)) {
    if (num_episodes == 1) return tracks_file;
    throw InputError("--tracks-file", tracks_file,
                     "a file name inside each episode (a path of its own only with one episode; --tracks gives one "
                     "file per episode)",
                     "a path, with " + std::to_string(num_episodes) + " episodes");
  }
  throw InputError("--tracks-file", tracks_file, "a file inside " + episode + " or a path to a tracks file",
                   "no such file in either place");
}

// The sources of `p4d <command>` (train or windows).
std::vector<WindowSource> Sources(const SourceArgs& args, const char* command) {
  if (!args.tracks.empty() && args.tracks.size() != args.episodes.size()) {
    const size_t count = args.episodes.size();
    throw InputError(command, "--tracks",
                     std::to_string(count) + (count == 1 ? " file" : " files") + " (one per episode)",
                     std::to_string(args.tracks.size()));
  }
  std::vector<WindowSource> sources;
  for (size_t e = 0; e < args.episodes.size(); ++e) {
    if (IsIndex(args.episodes[e])) {
      if (!args.tracks.empty()) {
        throw InputError(args.episodes[e], "--tracks", "no --tracks with a dataset index (it names them)", "--tracks");
      }
      for (WindowSource& s : IndexSources(args.episodes[e])) sources.push_back(std::move(s));
      continue;
    }
    sources.push_back({args.episodes[e], args.tracks.empty()
                                             ? TracksFileOf(args.episodes[e], args.tracks_file, args.episodes.size())
                                             : args.tracks[e]});
  }
  return sources;
}

}  // namespace

void RunTrainCommand(const TrainArgs& args) {
  const TrainOptions& o = args.options;
  o.Check();
  KeepLargeAllocations();
  ProgressBar progress;
  const TrainSummary s = RunTrain(Sources(args.sources, "train"), args.output, o, &progress);
  nlohmann::json options = o;
  WriteSummary({{"command", CommandLine()}, {"episodes", args.sources.episodes}, {"output", args.output},
                {"options", options}, {"summary", s}},
               (fs::path(args.output) / "summary.json").string());
  if (s.start_step > 0) Log("train", fmt::format("resumed from the checkpoint at step {}", s.start_step));
  Log("train", fmt::format("{} windows from {}; backbone {} parameters, point head {}", s.num_windows,
                           Count(s.num_episodes, "training episode"), s.parameters_backbone, s.parameters_head));
  Log("train", fmt::format("action L1 {:.4f} -> {:.4f}, point L1 {:.4f} -> {:.4f} (zero predictor {:.4f}; first "
                           "and last 10 steps); {:.0f} ms per step",
                           s.first_action_loss, s.last_action_loss, s.first_point_loss, s.last_point_loss,
                           s.last_zero_point_loss, s.ms_per_step));
  Log("train", fmt::format("final policy on {} training windows: point L1 {:.4f}, zero predictor {:.4f} ({:+.0f} %)",
                           std::min(s.num_windows, o.validation_windows), s.final_train_point_loss,
                           s.final_train_zero_point_loss,
                           100 * (s.final_train_point_loss / std::max(s.final_train_zero_point_loss, 1e-12) - 1)));
  if (!s.validation_episodes.empty()) {
    Log("train", fmt::format("validation ({}, {} windows): action L1 {:.4f}, point L1 {:.4f} (zero predictor {:.4f})",
                             Count(s.validation_episodes.size(), "episode"), s.validation_windows,
                             s.validation_action_loss, s.validation_point_loss, s.validation_zero_point_loss));
  }
  fmt::print("wrote {}/policy.pt (inference policy, no point head), losses.csv, losses.png, checkpoint/\n",
             args.output);
}

void RunWindowsCommand(const WindowsArgs& args) {
  args.options.Check();
  const WindowDataset dataset = WindowDataset::Load(Sources(args.sources, "windows"), args.options, nullptr);
  std::vector<int> indices = args.windows;
  if (indices.empty()) {
    for (int i = 0; i < dataset.size(); ++i) indices.push_back(i);
  }
  WriteWindows(dataset, indices, args.output);
  fmt::print("wrote {}: {} windows of {} points x {} steps\n", args.output, indices.size(), args.options.num_points,
             args.options.horizon);
}

void RunRolloutCommand(const RolloutArgs& args) {
  args.options.Check();
  const SimTask task = ReadTask(args.task);
  CheckOutputFolder("-o", args.output, {args.policy, args.model, args.task, task.motion_path});
  std::unique_ptr<SimModel> model = SimModel::Load(args.model, args.model_options);
  ProgressBar progress;
  const RolloutSummary s = RunRollout(args.policy, model.get(), task, args.output, args.options, &progress);
  nlohmann::json episodes = nlohmann::json::array();
  for (const RolloutEpisode& e : s.episodes) {
    episodes.push_back({{"seed", e.seed},
                        {"success", e.success},
                        {"frames", e.frames},
                        {"final_measure", e.final_measure},
                        {"grasps", e.grasps}});
  }
  WriteSummary({{"command", CommandLine()},
                {"policy", args.policy},
                {"model", args.model},
                {"task", args.task},
                {"options", OptionsJson(args.options)},
                {"successes", s.successes},
                {"episodes_run", s.episodes.size()},
                {"success_rate", s.success_rate},
                {"success_rate_ci95", {s.ci_low, s.ci_high}},
                {"ms_per_step", s.ms_per_step},
                {"video", s.video.empty() ? "" : fs::path(s.video).filename().string()},
                {"episodes", episodes}},
               (fs::path(args.output) / "rollouts.json").string());
  Log("rollout", fmt::format("{} of {} episodes succeeded: {:.0f} % (95 % interval {:.0f}-{:.0f} %); {:.0f} ms per "
                             "policy step",
                             s.successes, s.episodes.size(), 100 * s.success_rate, 100 * s.ci_low, 100 * s.ci_high,
                             s.ms_per_step));
  fmt::print("wrote {}/rollouts.json{}\n", args.output,
             s.video.empty() ? "" : ", " + fs::path(s.video).filename().string());
}


// One training step at B = 32, H = 8, N_p = 1024, d = 256 split into backbone and point head; the head against one
// matmul of its FLOPs; dataset windows per second on the pick and drawer samples.
void RunBenchTrain(int repetitions, int threads, const std::string& json) {
  KeepLargeAllocations();
  TrainBenchOptions options;
  options.repetitions = repetitions;
  options.threads = threads;
  for (const char* name : {"samples/tabletop_pick", "samples/drawer_open"}) {
    const std::string tracks = std::string(name) + "/gt_tracks.h5";
    if (std::filesystem::exists(tracks)) options.sources.push_back({name, tracks});
  }
  const TrainBenchResult r = RunTrainBenchmark(options);
  fmt::print("training step, B={} H={} N_p={} d={}, {} thread(s), median of {}:\n", options.batch_size,
             options.horizon, options.num_points, options.hidden_dim, options.threads, options.repetitions);
  fmt::print("| step | {:.0f} ms | backbone {:.0f} ms | point head {:.0f} ms | head share {:.1f} % |\n", r.step_ms,
             r.backbone_ms, r.head_ms, 100 * r.head_share);
  fmt::print("| head fwd+bwd {:.1f} GFLOP | {:.0f} ms | matmul of the same FLOPs {:.0f} ms | ratio {:.2f} |\n",
             r.head_gflop, r.head_ms, r.matmul_ms, r.head_to_matmul);
  if (r.windows_per_s > 0) fmt::print("| dataset | {:.0f} windows per second |\n", r.windows_per_s);
  if (!json.empty()) {
    WriteSummary({{"benchmark", "train"}, {"options", OptionsJson(options)}, {"threads", options.threads},
                  {"step_ms", r.step_ms}, {"backbone_ms", r.backbone_ms}, {"head_ms", r.head_ms},
                  {"head_share", r.head_share}, {"head_gflop", r.head_gflop}, {"matmul_ms", r.matmul_ms},
                  {"head_to_matmul", r.head_to_matmul}, {"windows_per_s", r.windows_per_s}},
                 json);
  }
}

}  // namespace p4d::cli
