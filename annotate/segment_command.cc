// p4d segment EPISODE -o OUT: foreground masks from a per-pixel depth background model (geometry/segment.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/stage_flags.h"
#include "geometry/episode.h"
#include "geometry/segment.h"

namespace p4d::cli {

nlohmann::json SegmentOptionsJson(const SegmentOptions& o) {
  return {{"background_quantile", o.background_quantile}, {"margin_m", o.margin_m}, {"margin_rel", o.margin_rel},
          {"max_model_frames", o.max_model_frames}, {"opening_px", o.opening_px}};
}

void AddSegmentFlags(CLI::App* sub, SegmentOptions* options) {
  SegmentOptions& o = *options;
  sub->add_option("--background-quantile", o.background_quantile,
                  "Quantile of a pixel's depths taken as background, (0, 1]")->capture_default_str();
  sub->add_option("--margin-m", o.margin_m, "Foreground: in front of the background by more than this, metres")
      ->capture_default_str();
  sub->add_option("--margin-rel", o.margin_rel, "Plus this fraction of the background depth")->capture_default_str();
  sub->add_option("--max-model-frames", o.max_model_frames, "Frames per camera for the model, [1, 10000]")
      ->capture_default_str();
  sub->add_option("--opening-px", o.opening_px, "Radius of the speck-removing opening, pixels, [0, 10]")
      ->capture_default_str();
}

namespace {

struct SegmentArgs {
  std::string episode;
  std::string output;
  std::string summary;
  SegmentOptions options;
};

void RunSegmentCommand(const SegmentArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  ProgressBar progress;
  const SegmentSummary s = RunSegment(episode, args.options, args.output, &progress);
  WriteSummary({{"command", CommandLine()}, {"episode", args.episode}, {"masks", args.output},
                {"frames", s.frames}, {"model_frames", s.model_frames}, {"cameras", s.cameras},
                {"foreground_fraction", s.foreground_fraction},
                {"background_valid_fraction", s.background_valid_fraction},
                {"options", SegmentOptionsJson(args.options)}},
               args.summary.empty() ? args.output + "/segment_summary.json" : args.summary);
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    Log("segment", fmt::format("{}: foreground {:.1f} % of pixels", s.cameras[c], 100 * s.foreground_fraction[c]));
  }
  fmt::print("wrote masks for {} cameras x {} frames under {}\n", s.cameras.size(), s.frames, args.output);
}

}  // namespace

void AddSegmentCommand(CLI::App* app) {
  auto args = std::make_shared<SegmentArgs>();
  CLI::App* sub = app->add_subcommand(
      "segment", "Foreground masks of fixed cameras from a per-pixel depth background model; -o EPISODE adds them "
                 "to the episode (<camera>/mask/) for p4d track.");
  sub->add_option("EPISODE", args->episode, "Episode folder")->required();
  sub->add_option("-o,--output", args->output, "Folder for <camera>/mask/<frame>.png (may be the episode)")
      ->required();
  sub->add_option("--summary", args->summary, "Summary JSON (default: <output>/segment_summary.json)");
  AddSegmentFlags(sub, &args->options);
  sub->callback([args] { RunSegmentCommand(*args); });
}

}  // namespace p4d::cli
