// p4d gt static EPISODE -o gt.h5: ground truth for a real recording of a static scene with known poses
// (tracks/static_gt.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "geometry/episode.h"
#include "tracks/static_gt.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace {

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
                {"hidden", {{"outside_image", s.hidden.outside_image}, {"no_depth", s.hidden.no_depth},
                            {"nearer", s.hidden.nearer}, {"farther", s.hidden.farther}}}},
               SummaryPath(args.summary, args.output));
  fmt::print("wrote {}: {} static points x {} frames, visible {:.1f} %\n", args.output, s.points, s.frames,
             100 * s.visible_fraction);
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
}

}  // namespace p4d::cli
