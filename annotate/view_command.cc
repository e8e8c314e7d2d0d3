// p4d view EPISODE TRACKS.h5 -o view.html: the offline 4D viewer page (export/view.h).
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/view_page.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "export/view.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace fs = std::filesystem;

std::string ViewerScript(const std::string& path) {
  const std::string where = !path.empty() ? path : P4D_VIEWER_BUNDLE;
  if (!fs::exists(where)) {
    throw InputError(where, "viewer script", "the bundled viewer (the build makes it with npm and esbuild: viewer/)",
                     "no such file");
  }
  return ReadFileToString(where);
}

nlohmann::json ViewSummaryJson(const ViewSummary& s) {
  return {{"bytes", s.bytes}, {"part_bytes", s.part_bytes}, {"frames", s.frames}, {"cameras", s.cameras},
          {"cloud_points", s.cloud_points}, {"cloud_points_per_frame", s.cloud_points_per_frame},
          {"tracks_drawn", s.tracks_drawn}};
}

namespace {

struct ViewArgs {
  std::string episode;
  std::string tracks;
  std::string gt;
  std::string output;
  std::string summary;
  std::string viewer_script;
  ViewOptions options;
};

void RunViewCommand(const ViewArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  std::vector<std::string> inputs = EpisodeInputs(episode);
  AppendGiven(&inputs, {args.tracks, args.gt, args.viewer_script});
  CheckOutputFile("-o", args.output, inputs);
  CheckOutputFile("--summary", SummaryPath(args.summary, args.output), inputs);
  const Tracks tracks = ReadTracks(args.tracks);
  RequireTracksOfEpisode(args.tracks, tracks, episode);
  std::vector<NamedTracks> sets = {{"tracks", &tracks}};
  Tracks gt;
  if (!args.gt.empty()) {
    gt = ReadTracks(args.gt);
    RequireTracksOfEpisode(args.gt, gt, episode);
    sets.push_back({"ground truth", &gt});
  }
  ProgressBar progress;
  const ViewSummary s = RunView(episode, sets, args.options, ViewerScript(args.viewer_script), args.output, &progress);
  WriteSummary(ViewSummaryJson(s), SummaryPath(args.summary, args.output));
  fmt::print("wrote {} ({:.1f} MB: {}, {}, {} cloud points)\n", args.output, s.bytes / 1e6, Count(s.frames, "frame"),
             Count(s.cameras, "camera"), s.cloud_points);
}

}  // namespace

void AddViewCommand(CLI::App* app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* sub = app->add_subcommand(
      "view", "The offline 4D viewer: one HTML file (three.js and the data inlined) that opens by double-click");
  sub->add_option("EPISODE", args->episode, "Episode folder (or FILE.hdf5#demo_N)")->required();
  sub->add_option("TRACKS", args->tracks, "Tracks file (HDF5)")->required();
  sub->add_option("--gt", args->gt, "Ground-truth tracks shown too (error lines when they have the same points)");
  sub->add_option("-o,--output", args->output, "Output page (.html)")->required();
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>.summary.json)");
  sub->add_option("--viewer-script", args->viewer_script, "The bundled viewer script (default: the build's)");
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunViewCommand(*args); });
}

}  // namespace p4d::cli
