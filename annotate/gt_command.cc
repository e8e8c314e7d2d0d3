// p4d gt static EPISODE -o gt.h5: ground truth for a real recording of a static scene with known poses
// (tracks/static_gt.h). p4d gt moving-scene EPISODE -o OUT: the same recording with its camera declared fixed, so
// that the scene moves through the images (a TUM-layout episode with identity poses and its ground truth).
#include <filesystem>
#include <fstream>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "core/atomic_file.h"
#include "geometry/episode.h"
#include "tracks/static_gt.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace {

namespace fs = std::filesystem;

// Why (camera, frame, point) triples were not visible, as the summaries write it.
nlohmann::json HiddenJson(const StaticGroundTruthSummary::Hidden& hidden) {
  return {{"outside_image", hidden.outside_image}, {"no_depth", hidden.no_depth}, {"nearer", hidden.nearer},
          {"farther", hidden.farther}};
}

struct StaticGtArgs {
  std::string episode;
  std::string output;
  std::string queries;
  std::string query_pixels;
  std::string summary;
  StaticGroundTruthOptions options;
};

void RunStaticGtCommand(const StaticGtArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  std::vector<std::string> inputs = EpisodeInputs(episode);
  if (!args.queries.empty()) inputs.push_back(args.queries);
  CheckOutputFile("-o", args.output, inputs);
  CheckOutputFile("--summary", SummaryPath(args.summary, args.output), inputs);
  const std::optional<Tracks> queries = LoadQueries(episode, args.queries, args.query_pixels);
  ProgressBar progress;
  StaticGroundTruthResult result =
      RunStaticGroundTruth({episode, queries ? &*queries : nullptr}, args.options, &progress);
  nlohmann::json options = OptionsJson(args.options);
  options["queries"] = args.queries;
  options["query_pixels"] = args.query_pixels;
  result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(episode.rig), args.episode};
  WriteTracks(result.tracks, args.output);
  const StaticGroundTruthSummary& s = result.summary;
  WriteSummary({{"command", "gt static"},
                {"episode", args.episode},
                {"tracks", args.output},
                {"options", options},
                {"frames", s.frames},
                {"points", s.points},
                {"visible_fraction", s.visible_fraction},
                {"visible_fraction_per_camera", s.visible_fraction_per_camera},
                {"hidden", HiddenJson(s.hidden)}},
               SummaryPath(args.summary, args.output));
  fmt::print("wrote {}: {} static points x {} frames, visible {:.1f} %\n", args.output, s.points, s.frames,
             100 * s.visible_fraction);
}

struct MovingSceneArgs {
  std::string episode;
  std::string output;
  int frames = 0;  // the first this many frames; 0 = all
  StaticGroundTruthOptions options;
};

// The episode's camera declared fixed, written into `folder` in the TUM layout: rgb.txt and depth.txt list the
// source's image files (absolute paths) at the colour image's time, groundtruth.txt holds the identity at every one,
// intrinsics.yaml the camera's intrinsics.
void WriteFixedCameraEpisode(const Episode& episode, const fs::path& folder) {
  std::ofstream rgb(folder / "rgb.txt"), depth(folder / "depth.txt"), poses(folder / "groundtruth.txt");
  const std::string header = fmt::format("# p4d gt moving-scene of {}: the camera declared fixed\n", episode.path);
  rgb << header << "# timestamp filename\n";
  depth << header << "# timestamp filename\n";
  poses << header << "# timestamp tx ty tz qx qy qz qw\n";
  for (int t = 0; t < episode.num_frames(); ++t) {
    const std::string stamp = fmt::format("{:.6f}", episode.timestamps_s[t]);
    rgb << stamp << ' ' << fs::absolute(episode.files[0][t].rgb).lexically_normal().string() << '\n';
    depth << stamp << ' ' << fs::absolute(episode.files[0][t].depth).lexically_normal().string() << '\n';
    poses << stamp << " 0 0 0 0 0 0 1\n";
  }
  WriteOpenCvIntrinsics(episode.rig.cameras[0].intrinsics, (folder / "intrinsics.yaml").string());
  if (!rgb || !depth || !poses) throw InputError(folder.string(), "files", "writable", "a write error");
}

void RunMovingSceneCommand(const MovingSceneArgs& args) {
  args.options.Check();
  Episode episode = OpenEpisode(args.episode);
  if (episode.layout != EpisodeLayout::kTum || episode.num_cameras() != 1) {
    throw InputError(args.episode, "layout", "a TUM-layout sequence (rgb.txt, depth.txt, groundtruth.txt)",
                     LayoutName(episode.layout));
  }
  if (args.frames < 0 || args.frames == 1) {
    throw InputError("--frames", "value", "0 (all) or at least 2", std::to_string(args.frames));
  }
  if (args.frames > 0 && args.frames < episode.num_frames()) {  // the first `frames` frames
    episode.frames.resize(args.frames);
    episode.timestamps_s.resize(args.frames);
    episode.files[0].resize(args.frames);
  }
  CheckOutputFolder("-o", args.output, EpisodeInputs(episode));
  const fs::path output = fs::path(args.output), staging = fs::path(args.output + ".tmp");
  fs::remove_all(staging);
  CreateOutputFolders(staging.string());  // removed if the run fails
  WriteFixedCameraEpisode(episode, staging);
  ProgressBar progress;
  const StaticGroundTruthResult result = RunStaticGroundTruth({episode, nullptr}, args.options, &progress);
  Tracks tracks = StaticTracksInCamera(result.tracks, episode, 0, PointLabel::kObject);
  const Episode fixed = OpenEpisode(staging.string());
  nlohmann::json options = OptionsJson(args.options);
  options["frames"] = args.frames;
  tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(fixed.rig),
                     fs::absolute(output).lexically_normal().string()};
  WriteTracks(tracks, (staging / "gt.h5").string());
  const StaticGroundTruthSummary& s = result.summary;
  WriteSummary({{"command", "gt moving-scene"},
                {"episode", args.episode},
                {"output", args.output},
                {"options", options},
                {"frames", s.frames},
                {"points", s.points},
                {"visible_fraction", s.visible_fraction},
                {"hidden", HiddenJson(s.hidden)}},
               (staging / "gt.summary.json").string());
  fs::remove_all(output);
  fs::rename(staging, output);
  fmt::print("wrote {}: a fixed-camera episode of {} frames and gt.h5 ({} points, visible {:.1f} %)\n", args.output,
             s.frames, s.points, 100 * s.visible_fraction);
}

void AddMovingSceneCommand(CLI::App* gt) {
  auto args = std::make_shared<MovingSceneArgs>();
  CLI::App* sub = gt->add_subcommand(
      "moving-scene",
      "A static scene filmed by a moving camera with known poses, turned into a moving scene before a fixed camera: "
      "OUT holds the episode with every pose the identity and gt.h5, `gt static`'s points in the camera's frame "
      "(track it with --queries OUT/gt.h5)");
  sub->add_option("EPISODE", args->episode, "TUM-layout sequence of a static scene with its camera poses")->required();
  sub->add_option("-o,--output", args->output, "Output folder (the fixed-camera episode and gt.h5)")->required();
  sub->add_option("--frames", args->frames, "Use the first this many frames (0 = all)");
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunMovingSceneCommand(*args); });
}

}  // namespace

void AddGtCommand(CLI::App* app) {
  CLI::App* gt = app->add_subcommand("gt", "Ground truth for real recordings")->require_subcommand(1);
  auto args = std::make_shared<StaticGtArgs>();
  CLI::App* sub = gt->add_subcommand(
      "static", "A static scene with known camera poses: each query stays at its query frame's depth point and is "
                "visible where the depth agrees (tracks/static_gt.h)");
  sub->add_option("EPISODE", args->episode, "Episode folder (any layout, e.g. a TUM sequence)")->required();
  sub->add_option("-o,--output", args->output, "Output tracks file (HDF5)")->required();
  AddQueryFlags(sub, &args->queries, &args->query_pixels);
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>.summary.json)");
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunStaticGtCommand(*args); });
  AddMovingSceneCommand(gt);
}

}  // namespace p4d::cli
