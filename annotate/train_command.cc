// p4d train EPISODE... -o OUT: the minimal Pri4R training loop (train/train.h); p4d windows: the training windows
// as HDF5, for inspection and for checking other readers.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "train/train.h"
#include "train/windows.h"

namespace p4d::cli {
namespace {
namespace fs = std::filesystem;

struct SourceArgs {
  std::vector<std::string> episodes;
  std::vector<std::string> tracks;      // explicit tracks files, one per episode
  std::string tracks_file = "tracks.h5";  // otherwise this file inside each episode
};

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

void AddSourceOptions(CLI::App* sub, SourceArgs* args) {
  sub->add_option("EPISODE", args->episodes,
                  "Episode folders (with actions.csv; proprio.csv optional), or a p4d batch dataset index "
                  "(OUT/index.json: its finished entries and their tracks)")
      ->required();
  sub->add_option("--tracks", args->tracks, "Tracks file of each episode, in episode order");
  sub->add_option("--tracks-file", args->tracks_file,
                  "Otherwise: the tracks file's name inside each episode, or with one episode its path")
      ->capture_default_str();
}

// p4d train takes the windows' flags with this prefix (--window-num-points), p4d windows takes them plain.
constexpr const char* kWindowFlagPrefix = "window-";

struct TrainArgs {
  SourceArgs sources;
  std::string output;
  TrainOptions options;
};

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

struct WindowsArgs {
  SourceArgs sources;
  std::string output;
  WindowOptions options;
  std::vector<int> windows;
};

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

}  // namespace

void AddTrainCommand(CLI::App* app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* sub = app->add_subcommand(kTorchCommands[0].name, kTorchCommands[0].description);
  AddSourceOptions(sub, &args->sources);
  sub->add_option("-o,--output", args->output, "Output folder (resumes from its checkpoint)")->required();
  AddOptionFlags(sub, &args->options.windows, kWindowFlagPrefix);
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunTrainCommand(*args); });

  auto windows = std::make_shared<WindowsArgs>();
  CLI::App* w = app->add_subcommand(kTorchCommands[1].name, kTorchCommands[1].description);
  AddSourceOptions(w, &windows->sources);
  w->add_option("-o,--output", windows->output, "HDF5 file")->required();
  AddOptionFlags(w, &windows->options);
  w->add_option("--windows", windows->windows, "Window indices (episode-major, then frame); default all");
  w->callback([windows] { RunWindowsCommand(*windows); });
}

}  // namespace p4d::cli
