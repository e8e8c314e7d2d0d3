// p4d synth OUT: writes the analytic synthetic scene as an episode with exact ground-truth tracks.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/synthetic/synthetic_scene.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct SynthArgs {
  std::string output;
  SyntheticSceneOptions options;
  PngOptions png;  // how the frames are written: not the scene (nor synth_options.json, nor gt_tracks.h5's metadata)
};

void RunSynth(const SynthArgs& args) {
  args.options.Check();
  args.png.Check();
  const nlohmann::json options = OptionsJson(args.options);
  const fs::path folder(args.output);
  const fs::path stamp = folder / "synth_options.json";
  // Resuming: a folder started with the same options keeps its finished images; other options are refused so that
  // two scenes are never mixed.
  // A run killed while writing the stamp leaves only its temporary file: removed, the folder counts as empty.
  if (fs::exists(folder)) RemoveStaleTemporaries(stamp.string());
  if (fs::exists(stamp)) {
    const nlohmann::json previous = nlohmann::json::parse(ReadFileToString(stamp.string()), nullptr, false);
    if (previous != options) {
      throw InputError(stamp.string(), "options", options.dump(), previous.dump() + " (remove the folder or choose another)");
    }
  } else if (fs::exists(folder) && !fs::is_empty(folder)) {
    throw InputError(folder.string(), "output folder", "a new or empty folder", "a non-empty folder without synth_options.json");
  }
  fs::create_directories(folder);
  WriteFileAtomically(stamp.string(), options.dump(2) + "\n");

  const SyntheticScene scene(args.options);
  ProgressBar progress;
  WriteSyntheticEpisode(scene, folder.string(), &progress, args.png.png_compression);

  Tracks tracks = Tracks::Zeros(scene.num_frames(), args.options.num_track_points);
  scene.GroundTruth(&tracks.points, &tracks.visible_per_camera, &tracks.label);
  for (const RigCamera& camera : scene.rig().cameras) tracks.camera_names.push_back(camera.name);
  const size_t tn = static_cast<size_t>(tracks.num_frames) * tracks.num_points;
  for (size_t c = 0; c < tracks.camera_names.size(); ++c) {
    const uint8_t* in_camera = tracks.camera_visibility(static_cast<int>(c));
    for (size_t i = 0; i < tn; ++i) tracks.visible[i] |= in_camera[i];
  }
  for (int t = 0; t < tracks.num_frames; ++t) {
    tracks.frame_numbers.push_back(t);
    tracks.timestamps_s.push_back(t / 30.0);
  }
  tracks.metadata = {P4D_VERSION, "p4d synth", options.dump(), RigToYaml(scene.rig()), folder.filename().string(),
                     /*hidden_positions_exact=*/true};
  WriteTracks(tracks, (folder / "gt_tracks.h5").string());
  fmt::print("wrote {} ({} x {}, {}x{}) and {} ({} ground-truth tracks)\n", folder.string(),
             Count(scene.rig().cameras.size(), "camera"), Count(scene.num_frames(), "frame"), args.options.width, args.options.height,
             (folder / "gt_tracks.h5").string(), tracks.num_points);
}

}  // namespace

void AddSynthCommand(CLI::App* app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* sub = app->add_subcommand("synth", "Write the analytic synthetic scene (table, sliding box, moving sphere) "
                                               "as an episode with exact ground-truth tracks (gt_tracks.h5).");
  sub->add_option("OUTPUT", args->output, "Output episode folder (new, or one to resume)")->required();
  AddOptionFlags(sub, &args->options);
  AddOptionFlags(sub, &args->png);
  sub->callback([args] { RunSynth(*args); });
}

}  // namespace p4d::cli
