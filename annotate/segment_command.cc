// p4d segment EPISODE -o OUT: foreground and instance masks from depth (geometry/segment.h), with the robot's
// bodies from its model when given (tracks/robot_kinematics.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/stage_flags.h"
#include "geometry/episode.h"
#include "geometry/segment/segment.h"
#include "tracks/sim/robot_kinematics.h"

namespace p4d::cli {

nlohmann::json SegmentOptionsJson(const SegmentOptions& o) {
  return {{"foreground", o.foreground},
          {"background_quantile", o.background_quantile},
          {"margin_m", o.margin_m},
          {"margin_rel", o.margin_rel},
          {"max_model_frames", o.max_model_frames},
          {"opening_px", o.opening_px},
          {"min_depth_m", o.min_depth_m},
          {"max_depth_m", o.max_depth_m},
          {"octomap_resolution_m", o.octomap_resolution_m},
          {"octomap_frames", o.octomap_frames},
          {"octomap_freed", o.octomap_freed},
          {"instances", o.instances},
          {"plane_distance_m", o.plane_distance_m},
          {"min_plane_fraction", o.min_plane_fraction},
          {"voxel_m", o.voxel_m},
          {"cluster_tolerance_m", o.cluster_tolerance_m},
          {"min_cluster_points", o.min_cluster_points},
          {"max_motion_m", o.max_motion_m},
          {"rigid_distance_m", o.rigid_distance_m},
          {"min_rigid_overlap", o.min_rigid_overlap},
          {"rigid_check_stride", o.rigid_check_stride},
          {"known_body_distance_m", o.known_body_distance_m},
          {"seed", o.seed}};
}

nlohmann::json SegmentSummaryJson(const SegmentSummary& s) {
  nlohmann::json values = nlohmann::json::array();
  for (const SegmentValue& v : s.values) {
    values.push_back({{"value", v.value}, {"label", v.label}, {"body", v.body}, {"rigid", v.rigid}, {"rigid_overlap", v.rigid_overlap},
                      {"first_frame", v.first_frame}, {"pixels", v.pixels}});
  }
  return {{"frames", s.frames}, {"model_frames", s.model_frames}, {"cameras", s.cameras},
          {"foreground_method", s.foreground_method}, {"foreground_fraction", s.foreground_fraction},
          {"background_valid_fraction", s.background_valid_fraction}, {"plane_found", s.plane_found},
          {"plane", s.plane}, {"octomap_voxels", s.octomap_voxels},
          {"octomap_freed_voxels", s.octomap_freed_voxels}, {"values", values},
          {"dropped_small_clusters", s.dropped_small_clusters}, {"dropped_plane", s.dropped_plane}};
}

void AddSegmentFlags(CLI::App* sub, SegmentOptions* options) {
  SegmentOptions& o = *options;
  sub->add_option("--foreground", o.foreground,
                  "Foreground: depth (per-pixel background of fixed cameras), octomap (static-scene occupancy, also "
                  "moving cameras) or auto")->capture_default_str();
  sub->add_option("--background-quantile", o.background_quantile,
                  "Quantile of a pixel's depths taken as background, (0, 1]")->capture_default_str();
  sub->add_option("--margin-m", o.margin_m, "Foreground: in front of the background by more than this, metres")
      ->capture_default_str();
  sub->add_option("--margin-rel", o.margin_rel, "Plus this fraction of the background depth")->capture_default_str();
  sub->add_option("--max-model-frames", o.max_model_frames, "Frames per camera for the model, [1, 10000]")
      ->capture_default_str();
  sub->add_option("--opening-px", o.opening_px, "Radius of the speck-removing opening, pixels, [0, 10]")
      ->capture_default_str();
  sub->add_option("--segment-min-depth-m", o.min_depth_m, "Valid depth from, metres")->capture_default_str();
  sub->add_option("--segment-max-depth-m", o.max_depth_m, "Valid depth up to, metres")->capture_default_str();
  sub->add_option("--octomap-resolution-m", o.octomap_resolution_m, "Static-scene voxel edge, metres, [0.002, 0.2]")
      ->capture_default_str();
  sub->add_option("--octomap-frames", o.octomap_frames,
                  "Frames per camera in the static map when every camera moves, [1, 1000]")->capture_default_str();
  sub->add_flag("!--no-octomap-freed", o.octomap_freed,
                "Static-map space later seen through (a body moved away) stays occupied");
  sub->add_flag("!--no-instances", o.instances,
                "One foreground value instead of instances (table plane removal, Euclidean clusters, identities "
                "over time, rigidity check)");
  sub->add_option("--plane-distance-m", o.plane_distance_m, "Table plane inlier distance, metres, > 0")
      ->capture_default_str();
  sub->add_option("--min-plane-fraction", o.min_plane_fraction,
                  "The plane is used when it holds this share of the static scene, [0, 1]")->capture_default_str();
  sub->add_option("--voxel-m", o.voxel_m, "Voxel edge of the clustered clouds, metres, > 0")->capture_default_str();
  sub->add_option("--cluster-tolerance-m", o.cluster_tolerance_m, "Euclidean clustering distance, metres")
      ->capture_default_str();
  sub->add_option("--min-cluster-points", o.min_cluster_points, "Smaller clusters (voxels) are noise, >= 1")
      ->capture_default_str();
  sub->add_option("--max-motion-m", o.max_motion_m,
                  "A point keeps the identity of the previous frame's nearest point within this, metres")
      ->capture_default_str();
  sub->add_option("--rigid-distance-m", o.rigid_distance_m, "Rigidity check: registered point distance, metres")
      ->capture_default_str();
  sub->add_option("--min-rigid-overlap", o.min_rigid_overlap, "Rigidity check: mean share within it, [0, 1]")
      ->capture_default_str();
  sub->add_option("--rigid-check-stride", o.rigid_check_stride, "Rigidity check: every this many frames, >= 1")
      ->capture_default_str();
  sub->add_option("--known-body-distance-m", o.known_body_distance_m,
                  "With a robot model: a pixel this close to the robot's surface is that body, metres")
      ->capture_default_str();
  sub->add_option("--segment-seed", o.seed, "Seed of the robot surface samples")->capture_default_str();
}

std::unique_ptr<KnownBodies> MakeKnownBodies(const std::string& robot_model, const Episode& episode,
                                             const SegmentOptions& options) {
  if (robot_model.empty()) return nullptr;
  // Samples spaced at half the labelling distance.
  const double spacing = 0.5 * options.known_body_distance_m;
  return MakeRobotSurface(robot_model, episode, 1 / (spacing * spacing), options.seed);
}

namespace {

struct SegmentArgs {
  std::string episode;
  std::string output;
  std::string summary;
  std::string robot_model;
  SegmentOptions options;
};

void RunSegmentCommand(const SegmentArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  ProgressBar progress;
  const std::unique_ptr<KnownBodies> known = MakeKnownBodies(args.robot_model, episode, args.options);
  const SegmentSummary s = RunSegment(episode, args.options, known.get(), args.output, &progress);
  nlohmann::json summary = SegmentSummaryJson(s);
  summary["command"] = CommandLine();
  summary["episode"] = args.episode;
  summary["masks"] = args.output;
  summary["robot_model"] = args.robot_model;
  summary["options"] = SegmentOptionsJson(args.options);
  WriteSummary(summary, args.summary.empty() ? args.output + "/segment_summary.json" : args.summary);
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
  fmt::print("wrote masks for {} cameras x {} frames and masks.yaml under {}\n", s.cameras.size(), s.frames,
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
  AddSegmentFlags(sub, &args->options);
  sub->callback([args] { RunSegmentCommand(*args); });
}

}  // namespace p4d::cli
