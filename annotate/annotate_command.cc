// p4d annotate EPISODE -o OUT: segment -> sample -> track -> export in one run; p4d viz: overlays alone.
#include <algorithm>
#include <filesystem>
#include <optional>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/stage_flags.h"
#include "annotate/view_page.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/folder_claim.h"
#include "export/overlay.h"
#include "export/ply.h"
#include "export/view.h"
#include "geometry/episode.h"
#include "geometry/frame_cache.h"
#include "geometry/read_ahead.h"
#include "geometry/frame_name.h"
#include "geometry/segment/segment.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace {
namespace fs = std::filesystem;

nlohmann::json OverlaySummaryJson(const OverlaySummary& s) {
  return {{"files", s.files}, {"files_written", s.files_written}, {"cameras_drawn", s.cameras},
          {"visible_drawn_fraction", s.visible_drawn_fraction}, {"inside_fraction", s.inside_fraction},
          {"codec", s.codec}, {"codec_fallback", s.fallback}};
}

nlohmann::json FrameCacheJson(const FrameCache::Counts& c) {
  constexpr double kMb = 1 << 20;
  return {{"images_stored", c.stored}, {"hits", c.hits}, {"images_not_stored", c.not_stored},
          {"stored_mb", c.stored_bytes / kMb}, {"raw_mb", c.raw_bytes / kMb}};
}

// Each stage's numbers, kept beside its output so that a resumed run's summary.json has them too.
constexpr const char* kStageSummary = "stage_summary.json";

// The stage summary `path` when it and the stage's `output` exist (a kill between the two writes leaves the output
// without it: the stage runs again); nullopt otherwise.
std::optional<nlohmann::json> KeptStage(const fs::path& output, const fs::path& path) {
  if (!fs::exists(output) || !fs::exists(path)) return std::nullopt;
  return nlohmann::json::parse(ReadFileToString(path.string()));
}

struct AnnotateArgs {
  std::string episode;
  std::string output;
  std::string masks = "auto";
  std::string queries;
  std::string query_pixels;
  std::string robot_model;
  EpisodeOptions episode_options;
  bool view = true;  // write OUT/view.html
  int64_t frame_cache_mb = kDefaultFrameCacheMb;  // see kDefaultFrameCacheMb (annotate/stage_flags.h)
  SegmentOptions segment;
  TrackerOptions track;
  OverlayOptions overlay;
};

// The masks the tracker uses: the episode's own (every camera has them), or masks computed by RunSegment into
// OUT/masks (foreground, instances, the robot's bodies with --robot-model), or none.
std::string PrepareMasks(const AnnotateArgs& args, Episode* episode, Progress* progress, nlohmann::json* summary) {
  bool all_have = episode->num_cameras() > 0;
  for (int c = 0; c < episode->num_cameras(); ++c) {
    all_have = all_have && episode->has_masks(c);
  }
  std::string source = args.masks;
  if (source == "depth") source = "segment";  // the earlier name of computed masks
  if (source == "auto") source = all_have ? "episode" : "segment";
  if (source == "episode" && !all_have) {
    throw InputError(episode->path, "mask", "masks for every camera (--masks episode)", "cameras without masks");
  }
  if (source == "none") {
    for (auto& camera_files : episode->files) {
      for (FrameFiles& files : camera_files) files.mask.clear();
    }
  }
  if (source != "segment") return source;
  const fs::path folder = fs::path(args.output) / "masks", staging = fs::path(args.output) / "masks.tmp";
  if (!fs::exists(folder)) {
    fs::remove_all(staging);
    const std::unique_ptr<KnownBodies> known = MakeKnownBodies(args.robot_model, *episode, args.segment);
    const SegmentSummary s = RunSegment(*episode, args.segment, known.get(), staging.string(), progress);
    // The stage's numbers travel with its output (renamed together): a resumed run reports them unchanged.
    const nlohmann::json stage = {{"segment", SegmentSummaryJson(s)}, {"segment_foreground", s.foreground_method}};
    WriteFileAtomically((staging / kStageSummary).string(), stage.dump(2) + "\n");
    CommitFolder(staging.string(), folder.string());
  }
  summary->update(nlohmann::json::parse(ReadFileToString((folder / kStageSummary).string())));
  for (int c = 0; c < episode->num_cameras(); ++c) {
    for (int t = 0; t < episode->num_frames(); ++t) {
      episode->files[c][t].mask =
          (folder / episode->rig.cameras[c].name / "mask" / FrameFileName(episode->frames[t])).string();
    }
  }
  episode->masks_yaml = (folder / "masks.yaml").string();
  return source;
}

void RunAnnotateCommand(const AnnotateArgs& args) {
  OneMallocArena();
  args.segment.Check();
  args.track.Check();
  args.overlay.Check();
  if (args.masks != "auto" && args.masks != "episode" && args.masks != "segment" && args.masks != "depth" &&
      args.masks != "none") {
    throw InputError("annotate", "--masks", "auto, episode, segment or none", args.masks);
  }
  Episode episode = OpenEpisode(args.episode, args.episode_options);
  UseFrameCache("annotate", args.frame_cache_mb, &episode);
  std::vector<std::string> inputs = EpisodeInputs(episode);
  AppendGiven(&inputs, {args.queries, args.query_pixels, args.robot_model});
  CheckOutputFolder("-o", args.output, inputs);
  // Everything that can be refused before work is, before OUT exists: the queries and the mask source.
  const std::optional<Tracks> queries = LoadQueries(episode, args.queries, args.query_pixels);
  if (args.masks == "episode") {
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (!episode.has_masks(c)) {
        throw InputError(episode.path, "mask", "masks for every camera (--masks episode)", "cameras without masks");
      }
    }
  }
  // A run that creates OUT and fails removes it (and whatever else it wrote: core/atomic_file.h OutputRun).
  CreateOutputFolders(args.output);
  const fs::path out(args.output);

  // The folder remembers the options it was made with: a run started again with the same ones completes it,
  // other ones are refused rather than mixing outputs.
  nlohmann::json options = {{"masks", args.masks},
                            {"queries", args.queries},
                            {"query_pixels", args.query_pixels},
                            {"segment", OptionsJson(args.segment)},
                            {"track", OptionsJson(args.track)},
                            {"overlay", OptionsJson(args.overlay)}};
  options["track"]["robot_model"] = args.robot_model;
  // Only options that differ from the defaults (a robomimic z-buffer's clip planes, say): folders made before
  // these options existed keep their fingerprint.
  if (OptionsJson(args.episode_options) != OptionsJson(EpisodeOptions{})) options["episode_options"] = OptionsJson(args.episode_options);
  if (!args.view) options["view"] = false;
  options["episode"] = fs::absolute(args.episode).lexically_normal().string();
  const fs::path marker = out / ".p4d_annotate";
  // A marker beside no output (a first run killed at once) holds nothing back: this run's options replace it.
  bool produced = false;
  for (const char* name : {"masks", "tracks.h5", "tracks.ply", "overlay", "view.html", "summary.json"}) {
    produced = produced || fs::exists(out / name);
  }
  const MarkerState marker_state = produced ? ReadMarker(marker.string(), options.dump()) : MarkerState::kAbsent;
  if (marker_state == MarkerState::kOther) {
    throw InputError(marker.string(), "options", "the options of this run (remove the folder or choose another)",
                     "those of an earlier run");
  }
  if (marker_state == MarkerState::kAbsent) WriteFileAtomically(marker.string(), options.dump());

  ProgressBar progress;
  nlohmann::json summary = {{"command", CommandLine()}, {"episode", args.episode}, {"options", options}};
  // The colour images tracking reads, decoded while segmentation works on depth (which its own read-ahead
  // decodes) where a core is free: geometry/read_ahead.h. (PrepareMasks points the episode's mask paths at the
  // computed masks meanwhile; this read-ahead reads the colour paths only.)
  std::vector<FrameRead> colour;
  for (int t = 0; t < episode.num_frames(); ++t) {
    for (int c = 0; c < episode.num_cameras(); ++c) colour.push_back({c, t, /*depth=*/false, /*color=*/true});
  }
  const FrameReadAhead colour_ahead(episode, std::move(colour));
  summary["masks"] = PrepareMasks(args, &episode, &progress, &summary);

  const std::string tracks_path = (out / "tracks.h5").string();
  const fs::path track_stage = out / "tracks.stage_summary.json";
  Tracks tracks;
  if (const std::optional<nlohmann::json> kept = KeptStage(tracks_path, track_stage)) {
    tracks = ReadTracks(tracks_path);
    summary["track"] = *kept;
  } else {
    const std::unique_ptr<PosedBodies> robot = MakePosedBodies(args.robot_model, episode);
    TrackerResult result = RunTrack({episode, queries ? &*queries : nullptr, robot.get()}, args.track, &progress);
    result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(episode.rig), args.episode};
    summary["track"] = TrackerSummaryJson(result.summary);
    WriteFileAtomically(track_stage.string(), summary["track"].dump(2) + "\n");  // before the output it describes
    WriteTracks(result.tracks, tracks_path);
    tracks = std::move(result.tracks);
  }
  const std::string ply_path = (out / "tracks.ply").string();
  if (!fs::exists(ply_path)) WriteTracksPly(tracks, ply_path, TracksPlyOptions{});
  const fs::path view_path = out / "view.html", view_stage = out / "view.stage_summary.json";
  if (args.view) {
    if (const std::optional<nlohmann::json> kept = KeptStage(view_path, view_stage)) {
      summary["view"] = *kept;
    } else {
      summary["view"] = ViewSummaryJson(RunView(episode, {{"tracks", &tracks}}, ViewOptions{}, ViewerScript(""),
                                                view_path.string(), &progress));
      WriteFileAtomically(view_stage.string(), summary["view"].dump(2) + "\n");
    }
  }
  const std::string result_line =
      fmt::format("masks: {}; {} tracks x {} frames, visible {:.1f} %", summary["masks"].get<std::string>(),
                  tracks.num_points, tracks.num_frames,
                  100.0 * std::count(tracks.visible.begin(), tracks.visible.end(), 1) /
                      std::max<size_t>(1, tracks.visible.size()));
  // The overlays, last: from the tracks they draw alone (the same images), the others freed first — the overlay
  // encoders' memory then comes beside a share of the tracks, not all of them.
  const Tracks drawn = DrawnTracks(tracks, args.overlay);
  tracks = Tracks{};
  summary["overlay"] =
      OverlaySummaryJson(RunOverlay(episode, drawn, args.overlay, (out / "overlay").string(), &progress));
  if (episode.frame_cache) summary["frame_cache"] = FrameCacheJson(episode.frame_cache->counts());
  WriteSummary(summary, (out / "summary.json").string());

  Log("annotate", result_line);
  fmt::print("wrote {}: tracks.h5, tracks.ply, overlay/ (videos and stills per camera), {}summary.json\n", args.output,
             args.view ? "view.html, " : "");
}

struct VizArgs {
  std::string episode;
  std::string tracks;
  std::string output;
  OverlayOptions overlay;
};

void RunVizCommand(const VizArgs& args) {
  OneMallocArena();
  args.overlay.Check();
  const Episode episode = OpenEpisode(args.episode);
  const Tracks tracks = ReadTracks(args.tracks);
  RequireTracksOfEpisode(args.tracks, tracks, episode);
  ProgressBar progress;
  const OverlaySummary s = RunOverlay(episode, tracks, args.overlay, args.output, &progress);
  WriteSummary(OverlaySummaryJson(s), (fs::path(args.output) / "viz_summary.json").string());
  fmt::print("wrote {} files under {} ({} already there)\n", s.files_written, args.output,
             s.files.size() - s.files_written);
}

}  // namespace

void AddAnnotateCommand(CLI::App* app) {
  auto args = std::make_shared<AnnotateArgs>();
  CLI::App* sub = app->add_subcommand(
      "annotate", "Annotate an episode end to end: foreground masks -> query sampling -> multi-view tracking -> "
                  "tracks.h5, tracks.ply, overlay videos and stills, view.html, summary.json. Resumes an interrupted run.");
  sub->add_option("EPISODE", args->episode, "Episode folder, or FILE.hdf5#demo_N (a robomimic demo)")->required();
  sub->add_option("-o,--output", args->output, "Output folder")->required();
  sub->add_option("--masks", args->masks,
                  "auto (the episode's masks when every camera has them, else computed: p4d segment's foreground "
                  "and instances), episode, segment (computed; `depth`, its earlier name, is accepted) or none")
      ->capture_default_str();
  AddQueryFlags(sub, &args->queries, &args->query_pixels);
  AddOptionFlags(sub, &args->episode_options);
  AddOptionFlags(sub, &args->segment, "segment-");
  AddOptionFlags(sub, &args->track);
  AddRobotModelFlag(sub, &args->robot_model);
  AddOptionFlags(sub, &args->overlay, "overlay-");
  sub->add_flag("--view,!--no-view", args->view, "Write OUT/view.html, the offline 4D viewer (p4d view)")
      ->capture_default_str();
  AddFrameCacheFlag(sub, &args->frame_cache_mb);
  sub->callback([args] { RunAnnotateCommand(*args); });

  auto viz = std::make_shared<VizArgs>();
  CLI::App* v = app->add_subcommand("viz", "Overlay videos and PNG stills of tracks over an episode's frames.");
  v->add_option("EPISODE", viz->episode, "Episode folder")->required();
  v->add_option("TRACKS", viz->tracks, "Tracks file (HDF5)")->required();
  v->add_option("-o,--output", viz->output, "Output folder")->required();
  AddOptionFlags(v, &viz->overlay);
  v->callback([viz] { RunVizCommand(*viz); });
}

}  // namespace p4d::cli
