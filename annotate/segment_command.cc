// p4d segment EPISODE -o OUT: foreground and instance masks from depth (geometry/segment/segment.h), with the robot's
// bodies from its model when given (tracks/sim/robot_kinematics.h).
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "geometry/episode.h"
#include "geometry/frame_cache.h"
#include "geometry/segment/segment.h"
#include "tracks/sim/robot_kinematics.h"

namespace p4d::cli {

nlohmann::json SegmentSummaryJson(const SegmentSummary& s) {
  nlohmann::json values = nlohmann::json::array();
  for (const SegmentValue& v : s.values) {
    values.push_back({{"value", v.value}, {"label", v.label}, {"body", v.body}, {"rigid", v.rigid}, {"rigid_overlap", v.rigid_overlap},
                      {"first_frame", v.first_frame}, {"frames", v.frames}, {"pixels", v.pixels}});
  }
  return {{"frames", s.frames}, {"model_frames", s.model_frames}, {"cameras", s.cameras},
          {"foreground_method", s.foreground_method}, {"foreground_fraction", s.foreground_fraction},
          {"background_valid_fraction", s.background_valid_fraction}, {"plane_found", s.plane_found},
          {"plane", s.plane}, {"octomap_voxels", s.octomap_voxels},
          {"octomap_freed_voxels", s.octomap_freed_voxels}, {"depth_noise_at_1m_m", s.depth_noise_at_1m_m},
          {"depth_noise_floor_m", s.depth_noise_floor_m}, {"values", values},
          {"dropped_small_clusters", s.dropped_small_clusters}, {"dropped_plane", s.dropped_plane},
          {"dropped_short_instances", s.dropped_short_instances}};
}

std::unique_ptr<KnownBodies> MakeKnownBodies(const std::string& robot_model, const Episode& episode,
                                             const SegmentOptions& options) {
  if (robot_model.empty()) return nullptr;
  // Samples spaced at half the labelling distance.
  const double spacing = 0.5 * options.known_body_distance_m;
  return MakeRobotSurface(robot_model, episode, 1 / (spacing * spacing), options.seed);
}

void AddFrameCacheFlag(CLI::App* sub, int64_t* frame_cache_mb) {
  sub->add_option("--frame-cache-mb", *frame_cache_mb,
                  "Decoded frames kept for the later passes, at most this many MB in an unlinked temporary file in "
                  "$TMPDIR (each frame decoded once, ahead of the passes), [0, 1000000]; 0 = none (same outputs)")
      ->capture_default_str();
}

void UseFrameCache(const std::string& command, int64_t frame_cache_mb, Episode* episode) {
  CheckOption(frame_cache_mb >= 0 && frame_cache_mb <= kMaxFrameCacheMb, command.c_str(), "frame_cache_mb", frame_cache_mb,
              "must be in [0, 1000000]");
  if (frame_cache_mb > 0) episode->frame_cache = std::make_shared<FrameCache>(frame_cache_mb << 20);
}

namespace {

struct SegmentArgs {
  std::string episode;
  std::string output;
  std::string summary;
  std::string robot_model;
  int64_t frame_cache_mb = kDefaultFrameCacheMb;  // see kDefaultFrameCacheMb (annotate/stage_flags.h)
  SegmentOptions options;
};

void RunSegmentCommand(const SegmentArgs& args) {
  args.options.Check();
  Episode episode = OpenEpisode(args.episode);
  UseFrameCache("segment", args.frame_cache_mb, &episode);
  // -o may be the episode itself (its masks are written beside its images), never one of its files.
  std::vector<std::string> inputs = EpisodeInputs(episode);
  AppendGiven(&inputs, {args.robot_model});
  CheckOutputFolder("-o", args.output, std::vector<std::string>(inputs.begin() + 1, inputs.end()));
  const std::string summary_path = args.summary.empty() ? args.output + "/segment_summary.json" : args.summary;
  if (!args.summary.empty()) CheckOutputFile("--summary", summary_path, inputs);
  ProgressBar progress;
  const std::unique_ptr<KnownBodies> known = MakeKnownBodies(args.robot_model, episode, args.options);
  const SegmentSummary s = RunSegment(episode, args.options, known.get(), args.output, &progress);
  nlohmann::json summary = SegmentSummaryJson(s);
  summary["command"] = CommandLine();
  summary["episode"] = args.episode;
  summary["masks"] = args.output;
  summary["robot_model"] = args.robot_model;
  summary["options"] = OptionsJson(args.options);
  WriteSummary(summary, summary_path);
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    Log("segment", fmt::format("{} ({}): foreground {:.1f} % of pixels", s.cameras[c], s.foreground_method[c],
                               100 * s.foreground_fraction[c]));
  }
  int rigid = 0, robot = 0;
  for (const SegmentValue& v : s.values) {
    rigid += v.rigid && v.label == "object";
    robot += v.label == "robot";
  }
  Log("segment", fmt::format("{} values: {} robot bodies, {} rigid and {} other instances; table plane {}",
                             s.values.size(), robot, rigid, s.values.size() - robot - rigid,
                             s.plane_found ? "found" : "not found"));
  fmt::print("wrote masks for {} x {} and masks.yaml under {}\n", Count(s.cameras.size(), "camera"), Count(s.frames, "frame"),
             args.output);
}

}  // namespace

void AddSegmentCommand(CLI::App* app) {
  auto args = std::make_shared<SegmentArgs>();
  CLI::App* sub = app->add_subcommand(
      "segment", "Foreground and instance masks from depth (and the robot's bodies from its model); -o EPISODE adds "
                 "them to the episode (<camera>/mask/, masks.yaml) for p4d track.");
  sub->add_option("EPISODE", args->episode, "Episode folder")->required();
  sub->add_option("-o,--output", args->output, "Folder for <camera>/mask/<frame>.png and masks.yaml (may be the "
                                               "episode)")->required();
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>/segment_summary.json)");
  sub->add_option("--robot-model", args->robot_model,
                  "Robot model (MJCF) posed by the episode's proprio.csv: pixels on its surface get its bodies")
      ->check(CLI::ExistingFile);
  AddOptionFlags(sub, &args->options);
  AddFrameCacheFlag(sub, &args->frame_cache_mb);
  sub->callback([args] { RunSegmentCommand(*args); });
}

}  // namespace p4d::cli
