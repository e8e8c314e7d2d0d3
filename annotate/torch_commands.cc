// The commands of p4d-train, the program that links libtorch (annotate/commands.h): train and windows, rollout, and
// the training step benchmark of `p4d bench train`.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "train/train.h"

namespace p4d::cli {

void AddTorchCommands(CLI::App* app) {
  AddTrainCommand(app);  // train and windows
  AddRolloutCommand(app);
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
