// p4d eval --gt GT.h5 (--pred PRED.h5|.npz | --baseline static|flow): TAPVid-3D metrics per camera and world metrics.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "geometry/rig.h"
#include "export/tapvid_npz.h"
#include "geometry/episode.h"
#include "tracks/tracker/flow_baseline.h"
#include "tracks/metrics.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct EvalArgs {
  std::string gt;
  std::string pred;
  std::string baseline;
  std::string rig;
  std::string pred_camera;
  std::string gt_camera;
  std::string episode;
  std::string summary;
  EvalOptions options;
};

// The "frozen" baseline: every point stays where it was at its query frame and is called visible everywhere.
Tracks StaticBaseline(const Tracks& gt) {
  Tracks pred = gt;
  pred.camera_names.clear();
  pred.visible_per_camera.clear();
  for (int t = 0; t < gt.num_frames; ++t) {
    for (int n = 0; n < gt.num_points; ++n) pred.point(t, n) = gt.point(gt.query_frame[n], n);
  }
  std::fill(pred.visible.begin(), pred.visible.end(), 1);
  return pred;
}

// The ground truth: a tracks file (HDF5) with the rig next to it or named; or a TAPVid-3D .npz in the frame of
// --gt-camera of --rig (the rig then holds that camera alone, and the npz's visibility is that camera's).
Tracks ReadGroundTruth(const EvalArgs& args, Rig* rig, std::string* rig_path) {
  if (fs::path(args.gt).extension() != ".npz") {
    Tracks gt = ReadTracks(args.gt);
    *rig = RigOfTracks(args.gt, gt, args.rig, rig_path);
    return gt;
  }
  if (args.rig.empty() || args.gt_camera.empty()) {
    throw InputError(args.gt, "--rig / --gt-camera", "the rig and the camera whose frame the .npz ground truth is in",
                     args.rig.empty() ? "no --rig" : "no --gt-camera");
  }
  *rig_path = args.rig;
  const Rig full = ReadRig(args.rig);
  const RigCamera* camera = full.Find(args.gt_camera);
  if (camera == nullptr) {
    throw InputError(args.rig, "cameras", "the camera of the .npz ground truth (--gt-camera '" + args.gt_camera + "')",
                     "none");
  }
  rig->cameras = {*camera};
  Tracks gt = ReadTapvidNpz(args.gt, *camera, {});
  gt.camera_names = {camera->name};
  gt.visible_per_camera = gt.visible;
  return gt;
}

nlohmann::json ToJson(const TrackMetrics& m) {
  nlohmann::json json = nlohmann::json::object();
  TrackMetrics::VisitFields([&](const char* name, auto member, TrackMetrics::Combine) { json[name] = m.*member; });
  return json;
}

void RunEvalCommand(const EvalArgs& args) {
  args.options.Check();
  if (args.pred.empty() == args.baseline.empty()) {
    throw InputError("eval", "--pred / --baseline", "exactly one of them", args.pred.empty() ? "neither" : "both");
  }
  // The default is <pred>.eval.json: <pred>.summary.json is the summary of the command that made the prediction.
  std::string json_path = args.summary;
  if (json_path.empty()) {
    fs::path path(args.pred.empty() ? args.gt + ".baseline" : args.pred);
    path.replace_extension("");
    json_path = path.string() + ".eval.json";
  }
  std::vector<std::string> inputs = {args.gt};
  AppendGiven(&inputs, {args.pred, args.rig, args.episode});
  CheckOutputFile("--summary", json_path, inputs);
  std::string rig_path;
  Rig rig;
  const Tracks gt = ReadGroundTruth(args, &rig, &rig_path);
  Tracks pred;
  if (args.baseline == "static") {
    pred = StaticBaseline(gt);
  } else if (args.baseline == "flow") {
    // --episode, else the episode the ground truth names, else its folder.
    const std::string named = EpisodeNamedBy(gt);
    const std::string episode_path = !args.episode.empty() ? args.episode
                                     : !named.empty()      ? named
                                                           : fs::path(args.gt).parent_path().string();
    ProgressBar progress;
    const Episode episode = OpenEpisode(episode_path);
    RequireTracksOfEpisode(args.gt, gt, episode);  // the flow is followed through the episode's frames
    pred = RunFlowChainingBaseline(episode, gt, &progress);
  } else if (fs::path(args.pred).extension() == ".npz") {
    const RigCamera* camera = rig.Find(args.pred_camera);
    if (camera == nullptr) {
      throw InputError(rig_path, "cameras", "the camera of the .npz prediction (--pred-camera '" + args.pred_camera +
                                                "')", "none");
    }
    const std::vector<int64_t> frames = FrameNumbersOf(gt);
    RequireFramesPosed(args.gt, frames, *camera, rig_path);
    pred = ReadTapvidNpz(args.pred, *camera, frames);
  } else {
    pred = ReadTracks(args.pred);
  }
  if (pred.num_points != gt.num_points || pred.num_frames != gt.num_frames) {
    throw InputError(
        args.pred, "shape",
        fmt::format("the ground truth's {} frames x {} points ({})", gt.num_frames, gt.num_points, args.gt),
        fmt::format("{} x {}", pred.num_frames, pred.num_points));
  }
  // The cameras scored (--cameras, else those of the ground truth's per-camera visibility) must be the rig's.
  for (const std::string& name : args.options.cameras.empty() ? gt.camera_names : args.options.cameras) {
    if (rig.Find(name) == nullptr) {
      throw InputError(rig_path.empty() ? "rig" : rig_path, "cameras",
                       "a camera '" + name + "' (scored: named by --cameras or the per-camera visibility of " +
                           args.gt + ")",
                       "none");
    }
    // Scored in each camera's frame: a moving camera's pose at each ground-truth frame number.
    RequireFramesPosed(args.gt, FrameNumbersOf(gt), *rig.Find(name), rig_path.empty() ? "the rig" : rig_path);
  }
  const EvalResult result = RunEval(gt, pred, rig, args.options);

  fmt::print("{:<14} {:>7} {:>7} {:>7}   {}\n", "camera", "3D-AJ", "APD", "OA", "pts_within 1 2 4 8 16 px");
  auto row = [](const std::string& name, const TrackMetrics& m) {
    fmt::print("{:<14} {:>7.2f} {:>7.2f} {:>7.2f}   {:.2f} {:.2f} {:.2f} {:.2f} {:.2f}\n", name,
               100 * m.average_jaccard, 100 * m.average_pts_within, 100 * m.occlusion_accuracy, 100 * m.pts_within[0],
               100 * m.pts_within[1], 100 * m.pts_within[2], 100 * m.pts_within[3], 100 * m.pts_within[4]);
  };
  for (size_t c = 0; c < result.cameras.size(); ++c) row(result.cameras[c], result.per_camera[c]);
  row("mean", result.camera_mean);
  row("world 1-16cm", result.world);
  nlohmann::json cameras = nlohmann::json::object();
  for (size_t c = 0; c < result.cameras.size(); ++c) cameras[result.cameras[c]] = ToJson(result.per_camera[c]);
  const nlohmann::json summary = {{"command", CommandLine()},
                                  {"gt", args.gt},
                                  {"pred", args.pred.empty() ? "baseline:" + args.baseline : args.pred},
                                  {"rig", rig_path},
                                  {"options", OptionsJson(args.options)},
                                  {"scaling", ChoiceName(kScalingChoices, args.options.scaling)},
                                  {"points", ChoiceName(kPointSubsetChoices, args.options.points)},
                                  {"points_scored", result.points_scored},
                                  {"short_side_px", args.options.short_side_px},
                                  {"thresholds_px", kTapVidThresholdsPx},
                                  {"world_thresholds_m", kWorldThresholdsM},
                                  {"cameras", cameras},
                                  {"camera_mean", ToJson(result.camera_mean)},
                                  {"world", ToJson(result.world)}};
  WriteSummary(summary, json_path);
}

}  // namespace

void AddEvalCommand(CLI::App* app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* sub = app->add_subcommand(
      "eval", "Score predicted tracks against ground truth: TAPVid-3D metrics (3D-AJ, APD, OA) in each camera's "
              "frame, and fixed world thresholds of 1-16 cm.");
  sub->add_option("--gt", args->gt, "Ground-truth tracks (HDF5, with per-camera visibility; or a TAPVid-3D .npz with "
                                    "--gt-camera and --rig)")->required();
  sub->add_option("--gt-camera", args->gt_camera, "The camera of --rig whose frame a .npz ground truth is in");
  sub->add_option("--pred", args->pred, "Predicted tracks (HDF5, or TAPVid-3D .npz with --pred-camera; the same "
                                        "points and frames)");
  sub->add_option("--pred-camera", args->pred_camera, "The camera whose frame a .npz prediction is in");
  sub->add_option("--baseline", args->baseline,
                  "Score a baseline instead of a prediction: static (every point frozen at its query position, "
                  "always visible) or flow (single-camera LK chaining lifted with depth, on --episode)")
      ->check(CLI::IsMember({"static", "flow"}));
  sub->add_option("--episode", args->episode, "flow baseline: the episode (default: the one the ground truth names, else its folder)");
  sub->add_option("--rig", args->rig, "Rig of the cameras (default: rig.yaml next to the ground truth, else the episode it names)");
  AddOptionFlags(sub, &args->options);
  sub->add_option("--summary", args->summary, "Metrics JSON, the stage's summary (default: <pred>.eval.json)");
  sub->callback([args] { RunEvalCommand(*args); });
}

}  // namespace p4d::cli
