// p4d track EPISODE -o tracks.h5: the multi-view 3D point tracker (tracks/tracker/tracker.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "tracks/sim/robot_kinematics.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {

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
          {"unseen_held", s.unseen_held},
          {"rigidity_corrected", s.rigidity_corrected},
          {"filter_restarts", s.filter_restarts},
          {"followed_observed", s.followed_observed},
          {"followed_by_neighbours", s.followed_by_neighbours},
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
          {"depth_noise_floor_m", s.depth_noise_floor_m},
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
    RequireTracksOfEpisode(queries_path, *queries, episode);  // and its frame numbers
  } else if (!query_pixels_path.empty()) {
    queries = PixelQueriesToTracks(episode, ReadPixelQueries(query_pixels_path), query_pixels_path);
  }
  return queries;
}

void AddQueryFlags(CLI::App* sub, std::string* queries, std::string* query_pixels) {
  sub->add_option("--queries", *queries,
                  "The points of this tracks file at their query frames instead of sampled ones, e.g. the ground "
                  "truth, so that p4d eval can score the result");
  sub->add_option("--query-pixels", *query_pixels,
                  "The surface at these pixels instead of sampled points: CSV rows camera,frame,u,v");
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
  std::vector<std::string> inputs = EpisodeInputs(episode);
  AppendGiven(&inputs, {args.queries, args.query_pixels, args.robot_model});
  CheckOutputFile("-o", args.output, inputs);
  CheckOutputFile("--summary", SummaryPath(args.summary, args.output), inputs);
  const std::optional<Tracks> queries = LoadQueries(episode, args.queries, args.query_pixels);
  ProgressBar progress;
  const std::unique_ptr<PosedBodies> robot = MakePosedBodies(args.robot_model, episode);
  TrackerResult result = RunTrack({episode, queries ? &*queries : nullptr, robot.get()}, args.options, &progress);
  nlohmann::json options = OptionsJson(args.options);
  options["robot_model"] = args.robot_model;
  options["queries"] = args.queries;
  options["query_pixels"] = args.query_pixels;
  result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(episode.rig), args.episode};
  WriteTracks(result.tracks, args.output);
  const TrackerSummary& s = result.summary;
  nlohmann::json summary = TrackerSummaryJson(s);
  summary.update({{"command", "track"}, {"episode", args.episode}, {"tracks", args.output}, {"options", options}});
  WriteSummary(summary,
               SummaryPath(args.summary, args.output));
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
               "otherwise; geometric per-camera visibility (tracks/tracker/tracker.h).");
  sub->add_option("EPISODE", args->episode, "Episode folder")->required();
  sub->add_option("-o,--output", args->output, "Output tracks file (HDF5)")->required();
  AddQueryFlags(sub, &args->queries, &args->query_pixels);
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>.summary.json)");
  AddOptionFlags(sub, &args->options);
  AddRobotModelFlag(sub, &args->robot_model);
  sub->callback([args] { RunTrackCommand(*args); });
}

}  // namespace p4d::cli
