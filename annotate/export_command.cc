// p4d export TRACKS -o OUT: tracks files to formats other tools open.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "export/ply.h"
#include "export/tapvid_npz.h"
#include "geometry/rig.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace {

struct ExportArgs {
  std::string tracks;
  std::string output;
  TracksPlyOptions ply;
  std::string camera;
  std::string rig;
};

void RunExport(const ExportArgs& args) {
  const std::string extension = std::filesystem::path(args.output).extension().string();
  if (extension != ".ply" && extension != ".npz") {
    throw InputError(args.output, "output extension", ".ply (polylines) or .npz (TAPVid-3D)", "'" + extension + "'");
  }
  args.ply.Check();
  const Tracks tracks = ReadTracks(args.tracks);
  if (extension == ".npz") {
    std::string rig_path;
    const Rig rig = RigOfTracks(args.tracks, tracks, args.rig, &rig_path);
    const RigCamera* camera = rig.Find(args.camera);
    if (camera == nullptr) {
      throw InputError(rig_path, "cameras", "the camera named by --camera ('" + args.camera + "')", "none");
    }
    // The npz is in the camera's frame: a moving camera's poses are looked up by frame number (a fixed camera's
    // frame numbers do not matter; docs/formats.md).
    const std::vector<int64_t> frames = FrameNumbersOf(tracks);
    RequireFramesPosed(args.tracks, frames, *camera, rig_path);
    WriteTapvidNpz(tracks, *camera, frames, args.output);
    fmt::print("wrote {} ({} tracks x {} frames in camera {})\n", args.output, tracks.num_points, tracks.num_frames,
               args.camera);
    return;
  }
  const TracksPlySummary summary = WriteTracksPly(tracks, args.output, args.ply);
  fmt::print("wrote {} ({} tracks x {} frames: {} vertices, {} edges)\n", args.output, tracks.num_points,
             tracks.num_frames, summary.vertices, summary.edges);
}

}  // namespace

void AddExportCommand(CLI::App* app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* sub = app->add_subcommand("export", "Export a tracks file: .ply = one polyline per track, coloured by time; .npz = TAPVid-3D arrays in one "
      "camera's frame (--camera).");
  sub->add_option("TRACKS", args->tracks, "Tracks file (HDF5)")->required();
  sub->add_option("-o,--output", args->output, "Output file; the format follows the extension (.ply, .npz)")->required();
  AddOptionFlags(sub, &args->ply);
  sub->add_option("--camera", args->camera, ".npz: the camera whose frame the tracks are written in");
  sub->add_option("--rig", args->rig, ".npz: rig file (default: rig.yaml next to the tracks file, else the episode the tracks file names)");
  sub->callback([args] { RunExport(*args); });
}

}  // namespace p4d::cli
