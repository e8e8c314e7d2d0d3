// p4d target TARGET -o board.png: draws a calibration target (to print, or as a simulation texture).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "calib/target.h"
#include "core/error.h"
#include "geometry/image.h"

namespace p4d::cli {
namespace {

struct TargetArgs {
  std::string target;
  std::string output;
  double pixels_per_m = 4000;
  PngOptions png;
};

void RunTarget(const TargetArgs& args) {
  args.png.Check();
  const CalibrationTarget target = ReadTarget(args.target);
  CheckOutputFile("-o", args.output, {args.target});
  const ColorImage image = DrawTarget(target, args.pixels_per_m);
  SaveColorPng(image, args.output, args.png.png_compression);
  const Eigen::Vector2d size = target.DrawnSize();
  Log("target", fmt::format("{} x {} px ({:.4f} x {:.4f} m at {} px/m) -> {}", image.width, image.height, size.x(),
                            size.y(), args.pixels_per_m, args.output));
}

}  // namespace

void AddTargetCommand(CLI::App* app) {
  auto args = std::make_shared<TargetArgs>();
  CLI::App* sub = app->add_subcommand(
      "target", "Draw a calibration target file (AprilTag grid, chessboard, ChArUco board or Kalibr AprilGrid) as a "
                "PNG, to print at the stated scale or to use as a simulation texture.");
  sub->add_option("TARGET", args->target, "Target file (YAML, docs/formats.md)")->required();
  sub->add_option("-o,--output", args->output, "Output PNG")->required();
  sub->add_option("--pixels-per-m", args->pixels_per_m,
                  "Drawing scale, pixels per metre; every tag bit, square, marker, gap and margin must be whole pixels")
      ->capture_default_str();
  AddOptionFlags(sub, &args->png);
  sub->callback([args] { RunTarget(*args); });
}

}  // namespace p4d::cli
