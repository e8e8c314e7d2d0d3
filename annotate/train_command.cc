// p4d train EPISODE... -o OUT: the minimal Pri4R training loop (train/train.h); p4d windows: the training windows
// as HDF5, for inspection and for checking other readers. The flags; the commands run in p4d-train
// (annotate/torch_commands.h).
#include <CLI/CLI.hpp>

#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/torch_commands.h"

namespace p4d::cli {
namespace {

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

}  // namespace

void AddTrainCommand(CLI::App* app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* sub = app->add_subcommand(
      "train", "Train the minimal Pri4R policy (point-track head + action head) on episodes and their tracks; "
               "export the inference policy without the head.");
  AddSourceOptions(sub, &args->sources);
  sub->add_option("-o,--output", args->output, "Output folder (resumes from its checkpoint)")->required();
  AddOptionFlags(sub, &args->options.windows, kWindowFlagPrefix);
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunTrainCommand(*args); });

  auto windows = std::make_shared<WindowsArgs>();
  CLI::App* w = app->add_subcommand(
      "windows", "Write the training windows (tracks, targets, masks, actions, proprio) of episodes as HDF5.");
  AddSourceOptions(w, &windows->sources);
  w->add_option("-o,--output", windows->output, "HDF5 file")->required();
  AddOptionFlags(w, &windows->options);
  w->add_option("--windows", windows->windows, "Window indices (episode-major, then frame); default all");
  w->callback([windows] { RunWindowsCommand(*windows); });
}

}  // namespace p4d::cli
