// p4d export TRACKS -o OUT: tracks files to formats other tools open.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"
#include "export/ply.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace {

struct ExportArgs {
  std::string tracks;
  std::string output;
  TracksPlyOptions ply;
};

void RunExport(const ExportArgs& args) {
  const std::string extension = std::filesystem::path(args.output).extension().string();
  if (extension != ".ply") {
    throw InputError(args.output, "output extension", ".ply (tracks as polylines)", "'" + extension + "'");
  }
  args.ply.Check();
  const Tracks tracks = ReadTracks(args.tracks);
  const TracksPlySummary summary = WriteTracksPly(tracks, args.output, args.ply);
  fmt::print("wrote {} ({} tracks x {} frames: {} vertices, {} edges)\n", args.output, tracks.num_points,
             tracks.num_frames, summary.vertices, summary.edges);
}

}  // namespace

void AddExportCommand(CLI::App* app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* sub = app->add_subcommand("export", "Export a tracks file: .ply = one polyline per track, coloured by time.");
  sub->add_option("TRACKS", args->tracks, "Tracks file (HDF5)")->required();
  sub->add_option("-o,--output", args->output, "Output file; the format follows the extension (.ply)")->required();
  sub->add_option("--frame-stride", args->ply.frame_stride, "Write every k-th frame, >= 1")->capture_default_str();
  sub->add_flag("--visible-only", args->ply.visible_only,
                "Drop hidden frames of each track and break its polyline there")
      ->capture_default_str();
  sub->callback([args] { RunExport(*args); });
}

}  // namespace p4d::cli
