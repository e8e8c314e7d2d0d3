// p4d lift EPISODE (--frame N | --all) -o cloud.ply: RGB-D frames to a fused world point cloud.
#include <algorithm>
#include <cmath>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "export/ply.h"
#include "geometry/lift/lift.h"

namespace p4d::cli {
namespace {

struct LiftArgs {
  std::string episode;
  int64_t frame = -1;  // frame number to lift
  bool all = false;    // lift and fuse every frame
  std::string output;
  std::string summary;
  LiftOptions options;
  EpisodeOptions episode_options;
};

nlohmann::json CountsJson(const LiftCounts& c) {
  return {{"pixels", c.pixels}, {"no_depth", c.no_depth}, {"out_of_range", c.out_of_range}, {"no_ray", c.no_ray},
          {"flying", c.flying}, {"cropped", c.cropped}, {"lifted", c.lifted}};
}


void RunLiftCommand(LiftArgs& args) {
  if ((args.frame >= 0) == args.all) {
    throw InputError("p4d lift: --frame / --all: expected exactly one of them, found " +
                     std::string(args.all ? "both" : "neither"));
  }
  args.options.Check();  // before any reading: bad options fail fast
  const Episode episode = OpenEpisode(args.episode, args.episode_options);
  const std::vector<std::string> inputs = EpisodeInputs(episode);
  CheckOutputFile("-o", args.output, inputs);
  CheckOutputFile("--summary", SummaryPath(args.summary, args.output), inputs);
  LiftInput input;
  input.episode = &episode;
  if (args.all) {
    for (int i = 0; i < episode.num_frames(); ++i) input.frame_indices.push_back(i);
  } else {
    const auto it = std::find(episode.frames.begin(), episode.frames.end(), args.frame);
    if (it == episode.frames.end()) {
      throw InputError(episode.path, "--frame", fmt::format("a frame number in {}..{}", episode.frames.front(),
                                                            episode.frames.back()), std::to_string(args.frame));
    }
    input.frame_indices.push_back(static_cast<int>(it - episode.frames.begin()));
  }
  ProgressBar progress;
  const LiftResult result = RunLift(input, args.options, &progress);
  WritePointCloudPly(result.cloud, args.output);

  nlohmann::json summary = {{"command", "lift"}, {"command_line", CommandLine()}, {"tool_version", P4D_VERSION},
                            {"episode", episode.path}, {"output", args.output}, {"options", OptionsJson(args.options)},
                            {"frames", result.summary.frames},
                            {"points_before_downsampling", result.summary.points_before_downsampling},
                            {"points", result.summary.points}, {"labels", result.cloud.has_labels()}};
  for (size_t i = 0; i < result.summary.cameras.size(); ++i) {
    const LiftCounts& c = result.summary.per_camera[i];
    summary["per_camera"][result.summary.cameras[i]] = CountsJson(c);
    Log("lift", fmt::format("{}: {} of {} pixels lifted ({} no depth, {} out of range, {} flying, {} cropped, {} no ray)",
                            result.summary.cameras[i], c.lifted, c.pixels, c.no_depth, c.out_of_range, c.flying,
                            c.cropped, c.no_ray));
  }
  WriteSummary(summary, SummaryPath(args.summary, args.output));
  fmt::print("wrote {} ({} points from {} frame(s), {} camera(s))\n", args.output, result.summary.points,
             result.summary.frames, result.summary.cameras.size());
}

}  // namespace

void AddLiftCommand(CLI::App* app) {
  auto args = std::make_shared<LiftArgs>();
  CLI::App* sub = app->add_subcommand("lift", "Lift RGB-D frames to a fused, coloured world point cloud (PLY).");
  sub->add_option("EPISODE", args->episode, "Episode folder")->required();
  sub->add_option("--frame", args->frame, "Frame number to lift (as in the image file names)");
  sub->add_flag("--all", args->all, "Lift and fuse every frame");
  sub->add_option("-o,--output", args->output, "Output PLY file (binary little-endian)")->required();
  sub->add_option("--summary", args->summary, "Summary JSON path (default: <output>.summary.json)");
  AddOptionFlags(sub, &args->options);
  AddOptionFlags(sub, &args->episode_options);
  sub->callback([args] { RunLiftCommand(*args); });
}

}  // namespace p4d::cli
