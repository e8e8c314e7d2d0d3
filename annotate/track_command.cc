// p4d track EPISODE -o tracks.h5: the multi-view 3D point tracker (tracks/tracker.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/stage_flags.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "tracks/sim/robot_kinematics.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {

nlohmann::json TrackerOptionsJson(const TrackerOptions& o) {
  return {{"num_points", o.num_points},
          {"seed", o.seed},
          {"foreground_share", o.foreground_share},
          {"query_frames", o.query_frames},
          {"min_depth_m", o.min_depth_m},
          {"max_depth_m", o.max_depth_m},
          {"edge_jump_rel", o.edge_jump_rel},
          {"workspace_min_m", o.workspace_min_m},
          {"workspace_max_m", o.workspace_max_m},
          {"lk_window_px", o.lk_window_px},
          {"lk_levels", o.lk_levels},
          {"max_fb_error_px", o.max_fb_error_px},
          {"depth_margin_m", o.depth_margin_m},
          {"depth_margin_rel", o.depth_margin_rel},
          {"neighbours", o.neighbours},
          {"max_neighbour_distance_m", o.max_neighbour_distance_m},
          {"still_px", o.still_px},
          {"static_background", o.static_background},
          {"rigidity_tolerance_m", o.rigidity_tolerance_m},
          {"depth_noise_at_1m_m", o.depth_noise_at_1m_m},
          {"parts", o.parts},
          {"flow_points_per_part", o.flow_points_per_part},
          {"part_depth_gate_m", o.part_depth_gate_m},
          {"part_inlier_m", o.part_inlier_m},
          {"min_part_spread_m", o.min_part_spread_m},
          {"surface_points", o.surface_points},
          {"surface_max_distance_m", o.surface_max_distance_m},
          {"surface_iterations", o.surface_iterations},
          {"templates", o.templates},
          {"max_template_error", o.max_template_error},
          {"max_template_shift_px", o.max_template_shift_px}};
}

nlohmann::json TrackerSummaryJson(const TrackerSummary& s) {
  return {{"frames", s.frames},
          {"points", s.points},
          {"query_frames", s.query_frames},
          {"foreground_points", s.foreground_points},
          {"cameras", s.cameras},
          {"visible_fraction_per_camera", s.visible_fraction_per_camera},
          {"visible_fraction", s.visible_fraction},
          {"flow_rejected", s.flow_rejected},
          {"occluded", s.occluded},
          {"slipped", s.slipped},
          {"reacquired", s.reacquired},
          {"propagated", s.propagated},
          {"rigidity_corrected", s.rigidity_corrected},
          {"parts", s.parts},
          {"kinematic_parts", s.kinematic_parts},
          {"kinematic_part_frames", s.kinematic_part_frames},
          {"joined_parts", s.joined_parts},
          {"part_fits_rigid", s.part_fits_rigid},
          {"part_fits_translation", s.part_fits_translation},
          {"part_relocalised", s.part_relocalised},
          {"part_frames_held", s.part_frames_held},
          {"template_matched", s.template_matched},
          {"template_rejected", s.template_rejected},
          {"off_segment", s.off_segment},
          {"depth_noise_at_1m_m", s.depth_noise_at_1m_m},
          {"background_drift_m", s.background_drift_m}};
}

std::optional<Tracks> LoadQueries(const Episode& episode, const std::string& queries_path,
                                  const std::string& query_pixels_path) {
  if (!queries_path.empty() && !query_pixels_path.empty()) {
    throw InputError("--queries / --query-pixels", "queries", "one of the two", "both");
  }
  std::optional<Tracks> queries;
  if (!queries_path.empty()) {
    queries = ReadTracks(queries_path);
    if (queries->num_frames != episode.num_frames()) {
      throw InputError(queries_path, "frames", fmt::format("{} frames like the episode", episode.num_frames()),
                       std::to_string(queries->num_frames));
    }
  } else if (!query_pixels_path.empty()) {
    queries = PixelQueriesToTracks(episode, ReadPixelQueries(query_pixels_path), query_pixels_path);
  }
  return queries;
}

void AddRobotModelFlag(CLI::App* sub, std::string* robot_model) {
  sub->add_option("--robot-model", *robot_model,
                  "Robot model (MJCF) naming the bodies of masks.yaml: those parts are posed by forward kinematics "
                  "from the episode's proprio.csv instead of tracked")
      ->check(CLI::ExistingFile);
}

std::unique_ptr<PosedBodies> MakePosedBodies(const std::string& robot_model, const Episode& episode) {
  if (robot_model.empty()) return nullptr;
  return std::make_unique<RobotKinematics>(robot_model, episode);
}

void AddTrackerFlags(CLI::App* sub, TrackerOptions* options) {
  TrackerOptions& o = *options;
  sub->add_option("--num-points", o.num_points, "Queries sampled, [1, 100000]")->capture_default_str();
  sub->add_option("--seed", o.seed, "Seed of the query sampling")->capture_default_str();
  sub->add_option("--foreground-share", o.foreground_share, "Share of queries on masked pixels, [0, 1]")
      ->capture_default_str();
  sub->add_option("--query-frames", o.query_frames,
                  "Frames at which queries are sampled (the points are split evenly between them)")
      ->capture_default_str();
  sub->add_option("--min-depth-m", o.min_depth_m, "Valid depth from, metres")->capture_default_str();
  sub->add_option("--max-depth-m", o.max_depth_m, "Valid depth up to, metres")->capture_default_str();
  sub->add_option("--edge-jump-rel", o.edge_jump_rel, "Depth edge: 3x3 depth range above this x depth, > 0")
      ->capture_default_str();
  sub->add_option("--workspace-min-m", o.workspace_min_m, "Workspace box minimum x y z, world metres");
  sub->add_option("--workspace-max-m", o.workspace_max_m, "Workspace box maximum x y z, world metres");
  sub->add_option("--lk-window-px", o.lk_window_px, "Lucas-Kanade window, odd pixels, [5, 61]")->capture_default_str();
  sub->add_option("--lk-levels", o.lk_levels, "Pyramid levels, [0, 6]")->capture_default_str();
  sub->add_option("--max-fb-error-px", o.max_fb_error_px, "Forward-backward error limit, pixels, > 0")
      ->capture_default_str();
  sub->add_option("--depth-margin-m", o.depth_margin_m, "Depth consistency margin, metres, >= 0")
      ->capture_default_str();
  sub->add_option("--depth-margin-rel", o.depth_margin_rel, "Plus this fraction of the depth, >= 0")
      ->capture_default_str();
  sub->add_option("--rigidity-tolerance-m", o.rigidity_tolerance_m,
                  "Updates off their neighbours' rigid motion by more are replaced by it, metres (0 = off)")
      ->capture_default_str();
  sub->add_flag("!--no-static-background", o.static_background,
                "Track background queries too (by default, with masks and fixed cameras, they stay still)");
  sub->add_option("--still-px", o.still_px, "Flow below this keeps a point where it was, pixels, >= 0")
      ->capture_default_str();
  sub->add_option("--depth-noise-at-1m-m", o.depth_noise_at_1m_m,
                  "Depth noise sigma at 1 m (grows with depth^2), metres; margins widen by 3 sigma; -1 = estimate")
      ->capture_default_str();
  sub->add_option("--parts", o.parts,
                  "Rigid parts: masks (each mask value is one rigid body), none (points alone), auto (masks when every "
                  "camera has masks and the episode a masks.yaml)")
      ->capture_default_str();
  sub->add_option("--flow-points-per-part", o.flow_points_per_part,
                  "Points of a rigid part flowed per camera and frame, 0 = all")
      ->capture_default_str();
  sub->add_option("--part-depth-gate-m", o.part_depth_gate_m,
                  "A part's flow result is kept when its depth is within this of the prediction, metres, >= 0")
      ->capture_default_str();
  sub->add_option("--part-inlier-m", o.part_inlier_m, "Robust part fit: inlier distance floor, metres, > 0")
      ->capture_default_str();
  sub->add_option("--min-part-spread-m", o.min_part_spread_m,
                  "Parts whose inliers spread less off a line update their translation only, metres, >= 0")
      ->capture_default_str();
  sub->add_option("--surface-points", o.surface_points,
                  "Model points per part registered to its masked depth each frame (0 = flow only), [0, 100000]")
      ->capture_default_str();
  sub->add_option("--surface-max-distance-m", o.surface_max_distance_m,
                  "Registration association distance, metres, > 0")
      ->capture_default_str();
  sub->add_option("--surface-iterations", o.surface_iterations, "Registration Gauss-Newton steps, [1, 100]")
      ->capture_default_str();
  sub->add_flag("!--no-templates", o.templates, "Do not match points against their query-frame appearance");
  sub->add_option("--max-template-error", o.max_template_error,
                  "Template matches with a larger mean absolute grey difference are rejected, grey levels, > 0")
      ->capture_default_str();
  sub->add_option("--max-template-shift-px", o.max_template_shift_px,
                  "Largest correction a template match may make to the flow's result, pixels, > 0")
      ->capture_default_str();
  sub->add_option("--neighbours", o.neighbours,
                  "Points tracked alone: at least this many Delaunay-graph neighbours, [3, 64]")->capture_default_str();
  sub->add_option("--max-neighbour-distance-m", o.max_neighbour_distance_m,
                  "Points tracked alone: no neighbour farther than this, metres")->capture_default_str();
}

namespace {

struct TrackArgs {
  std::string episode;
  std::string output;
  std::string queries;
  std::string query_pixels;
  std::string summary;
  std::string robot_model;
  TrackerOptions options;
};

void RunTrackCommand(const TrackArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  const std::optional<Tracks> queries = LoadQueries(episode, args.queries, args.query_pixels);
  ProgressBar progress;
  const std::unique_ptr<PosedBodies> robot = MakePosedBodies(args.robot_model, episode);
  TrackerResult result = RunTrack({episode, queries ? &*queries : nullptr, robot.get()}, args.options, &progress);
  nlohmann::json options = TrackerOptionsJson(args.options);
  options["robot_model"] = args.robot_model;
  options["queries"] = args.queries;
  options["query_pixels"] = args.query_pixels;
  result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(episode.rig), args.episode};
  WriteTracks(result.tracks, args.output);
  const TrackerSummary& s = result.summary;
  nlohmann::json summary = TrackerSummaryJson(s);
  summary.update({{"command", "track"}, {"episode", args.episode}, {"tracks", args.output}, {"options", options}});
  WriteSummary(summary,
               args.summary.empty() ? DefaultSummaryPath(args.output) : args.summary);
  fmt::print("wrote {}: {} tracks x {} frames ({} foreground), visible {:.1f} %, background drift {:.2f} mm\n",
             args.output, s.points, s.frames, s.foreground_points, 100 * s.visible_fraction,
             1000 * s.background_drift_m);
}

}  // namespace

void AddTrackCommand(CLI::App* app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* sub = app->add_subcommand(
      "track", "Track 3D points through an episode: rigid parts from instance masks followed by optical flow, "
               "query-frame templates and registration to their depth (or the robot's kinematics), points alone "
               "otherwise; geometric per-camera visibility (tracks/tracker.h).");
  sub->add_option("EPISODE", args->episode, "Episode folder")->required();
  sub->add_option("-o,--output", args->output, "Output tracks file (HDF5)")->required();
  sub->add_option("--queries", args->queries,
                  "Track the points of this tracks file (at its query frame) instead of sampling, e.g. the "
                  "ground truth, so that p4d eval can score the result");
  sub->add_option("--query-pixels", args->query_pixels,
                  "Track the surface at these pixels instead of sampling: CSV rows camera,frame,u,v");
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>.summary.json)");
  AddTrackerFlags(sub, &args->options);
  AddRobotModelFlag(sub, &args->robot_model);
  sub->callback([args] { RunTrackCommand(*args); });
}

}  // namespace p4d::cli
