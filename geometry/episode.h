// An episode: the recorded RGB-D frames of one demonstration, with its rig.
//
// Five layouts are read (docs/formats.md):
//  - the P4D layout, a folder with `rig.yaml` and per camera `<name>/rgb/<frame>.png|jpg`,
//    `<name>/depth/<frame>.png` (16-bit, 0 = no depth) and optionally `<name>/mask/<frame>.png`; optional
//    `timestamps.txt` ("frame seconds" per line);
//  - the TUM RGB-D layout (`rgb.txt`, `depth.txt`, `groundtruth.txt`), read as a one-camera episode named "rgb"
//    with moving poses, depth factor 5000 and nearest-timestamp association;
//  - a demo of a robomimic HDF5 file, "FILE.hdf5#demo_N": per camera `obs/<cam>_image` [T, H, W, 3] uint8 and
//    `obs/<cam>_depth` [T, H, W(, 1)] float, with the demo's `camera_info` attribute (JSON, per camera `intrinsics` K
//    and `extrinsics` world_from_camera as robosuite computes them). The depth is metric and top-down as robomimic's
//    `dataset_states_to_obs.py --depth` stores it, or robosuite's raw normalised z-buffer, bottom-up
//    (z = near / (1 - d (1 - near / far))): detected from the values (EpisodeOptions::robomimic_depth), said in
//    Episode::depth_source. Eye-in-hand cameras (extrinsics relative to the gripper) are left out and counted;
//  - a ROS 1 bag, "FILE.bag", read in place (geometry/rosbag/, layout "rosbag"): its cameras' colour and depth
//    topics paired by header stamp, decoded on demand like the import's (docs/formats.md);
//  - a ROS 2 recording, a rosbag2 folder (metadata.yaml, no rig.yaml), "FILE.mcap" or "FILE.db3", read in place the
//    same way (geometry/rosbag2/, layout "rosbag2").
//
// Each layout is read by an EpisodeFormat (below): the P4D and TUM folders by geometry itself, robomimic demos and
// ROS bags by the libraries the program registers at start-up, so that geometry links neither HDF5 nor ROS.
//
// OpenEpisode only lists and checks the files; images are decoded on demand by LoadFrame so that memory does not
// grow with episode length.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d {

// robomimic layout: how depth datasets are encoded.
enum class Hdf5Depth {
  kAuto,     // a z-buffer when every value of the first frame is in [0, 1] and their median is above 0.9, else metric
  kMetric,   // metres, rows top-down (robomimic's dataset_states_to_obs.py --depth)
  kZBuffer,  // robosuite's normalised depth buffer, rows bottom-up (the images too)
};

struct EpisodeOptions {
  // TUM layout: largest time difference for associating an RGB frame with a depth frame and a ground-truth pose
  // (the value of TUM's associate.py).
  double tum_max_time_difference_s = 0.02;
  // TUM layout: the camera pose at an image's time is interpolated (linear, slerp) between the ground-truth poses
  // around it when they are at most this far apart; otherwise the nearest pose within tum_max_time_difference_s.
  double tum_max_pose_gap_s = 0.1;
  // TUM layout: fewest frames left after dropping entries with missing files or no depth or pose.
  int tum_min_frames = 1;
  // robomimic layout: how the depth datasets are encoded (Hdf5Depth).
  Hdf5Depth robomimic_depth = Hdf5Depth::kAuto;
  // robomimic layout, z-buffer depth: the near and far clip planes, metres (MuJoCo: znear and zfar × the model's
  // extent); 0 = not known (a z-buffer file is refused then).
  double robomimic_znear_m = 0;
  double robomimic_zfar_m = 0;
  // ROS bag episodes (FILE.bag): the colour-depth and camera-camera pairing tolerance, milliseconds
  // (RosbagImportOptions::sync_tolerance_ms of p4d import rosbag).
  double rosbag_sync_tolerance_ms = 20;

  // The fields with their meaning, unit and range (core/options.h): Check() and the CLI flags.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"tum_max_time_difference_s", &tum_max_time_difference_s,
                        "TUM layout: largest RGB/depth/pose time difference for association, seconds, (0, 1]",
                        AboveUpTo(0, 1)});
    visit(Field<double>{"tum_max_pose_gap_s", &tum_max_pose_gap_s,
                        "TUM layout: poses are interpolated between ground-truth poses at most this far apart, "
                        "seconds, >= 0 (0 = nearest pose only)",
                        AtLeast(0, "0 = nearest pose only")});
    visit(Field<int>{"tum_min_frames", &tum_min_frames,
                     "TUM layout: fewest frames left after dropping entries with missing files, no depth or no pose, "
                     ">= 1",
                     AtLeast(1)});
    visit(EnumField<Hdf5Depth>{"robomimic_depth", &robomimic_depth,
                               "robomimic layout: depth encoding: auto, metric (top-down) or zbuffer (bottom-up)",
                               {{"auto", Hdf5Depth::kAuto}, {"metric", Hdf5Depth::kMetric},
                                {"zbuffer", Hdf5Depth::kZBuffer}}});
    visit(Field<double>{"robomimic_znear_m", &robomimic_znear_m,
                        "robomimic layout, z-buffer depth: near clip plane, metres, >= 0 (0 = unknown)", AtLeast(0)});
    visit(Field<double>{"robomimic_zfar_m", &robomimic_zfar_m,
                        "robomimic layout, z-buffer depth: far clip plane, metres, >= 0 (0 = unknown)", AtLeast(0)});
    visit(Field<double>{"rosbag_sync_tolerance_ms", &rosbag_sync_tolerance_ms,
                        "ROS bag episodes (.bag): colour-depth and camera-camera pairing tolerance, milliseconds, in "
                        "(0, 1000]",
                        AboveUpTo(0, 1000)});
  }
  // Throws InputError "EpisodeOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

struct FrameFiles {
  std::string rgb;    // path of the colour image
  std::string depth;  // path of the 16-bit depth image
  std::string mask;   // path of the mask image, empty when the camera has none for this frame
};

struct RgbdFrame;
struct Episode;
class FrameCache;

// The layouts of the opening.
enum class EpisodeLayout { kP4d, kTum, kRobomimic, kRosbag, kRosbag2 };

// The layout's name in messages, `p4d info` and JSON: "p4d", "tum", "robomimic", "rosbag", "rosbag2".
const char* LayoutName(EpisodeLayout layout);

// Where the frames of an episode that is not a folder of image files come from (a robomimic HDF5 demo:
// geometry/robomimic/robomimic_episode.h; a ROS bag: geometry/rosbag/). Set by the opener of such episodes; LoadFrame
// and friends go through it.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Camera `camera`'s frame `frame_index`: its colour when `color`, its depth when `depth` (the other left empty).
  virtual RgbdFrame Load(const Episode& episode, int camera, int frame_index, bool color, bool depth) const = 0;
  // The frame's depth for error messages, e.g. "FILE.hdf5: DATASET[frame]".
  virtual std::string DepthName(int camera, int frame_index) const = 0;
};

struct Episode {
  std::string path;    // the folder that was opened, "FILE.hdf5#demo_N" or "FILE.bag"
  EpisodeLayout layout = EpisodeLayout::kP4d;
  Rig rig;
  // Frame numbers shared by all cameras, ascending. Frame index i (0-based) refers to frames[i].
  std::vector<int64_t> frames;
  // Seconds per frame index; empty when the episode has no timestamps.
  std::vector<double> timestamps_s;
  // files[camera][frame index], cameras in rig order.
  std::vector<std::vector<FrameFiles>> files;
  // The file naming the mask values (masks.yaml, docs/formats.md): <path>/masks.yaml when it exists, else empty.
  // `p4d annotate` points it at the masks it computed.
  std::string masks_yaml;
  // TUM layout: RGB frames without a depth frame or pose within the time tolerance (dropped, counted here).
  int64_t unassociated_frames = 0;
  // TUM layout: list entries whose image file is absent (an excerpt, a partial download: dropped, counted here).
  int64_t missing_files = 0;
  // Where the intrinsics came from: "rig.yaml", "intrinsics.yaml", "TUM freiburgN (published calibration)" or
  // "ROS defaults (sequence not identified)".
  std::string intrinsics_source;
  // Episodes that are no folder of image files (robomimic demos): where their frames come from; null otherwise.
  std::shared_ptr<const FrameSource> frame_source;
  // Decoded frames kept for later passes (geometry/frame_cache.h; `p4d annotate` sets one): the loaders below look
  // images up there first and store what they decode. Null: every load decodes.
  std::shared_ptr<FrameCache> frame_cache;
  // robomimic layout: how the depth was read ("metric, top-down (…)" or "normalised z-buffer, …"), and the cameras
  // left out (eye-in-hand) with the reason.
  std::string depth_source;
  std::vector<std::string> skipped_cameras;

  int num_cameras() const { return static_cast<int>(rig.cameras.size()); }
  int num_frames() const { return static_cast<int>(frames.size()); }
  bool has_masks(int camera) const;
};

// An episode path naming a demo of an HDF5 file: "FILE.hdf5#demo_N" (or .h5).
struct DemoPath {
  std::string file;  // FILE.hdf5
  std::string demo;  // demo_N
};

// The file and demo `episode` names; nullopt for anything else (a folder).
std::optional<DemoPath> ParseDemoPath(const std::string& episode);

// Whether `path` names an HDF5 file by its extension (.hdf5, .h5).
bool IsHdf5FileName(const std::string& path);

// Opens and checks an episode (a folder, "FILE.hdf5#demo_N", a ROS bag) by the first registered format that claims
// it. Throws InputError for: a path no format claims ("<path>: episode: expected an episode folder, found no such
// folder"), a missing rig file, an empty episode, a camera folder or image folder missing, image files whose names
// are not frame numbers, frames present in one camera (or in rgb/) but missing in another (or in depth/), a moving
// camera without a pose for a frame, malformed TUM lists.
Episode OpenEpisode(const std::string& path, const EpisodeOptions& options = {});

// An episode format: its name, whether a path is one of its episodes (by the name, or a look at the folder; nothing
// read yet) and its opener (InputError for a path it claims but cannot open).
struct EpisodeFormat {
  std::string name;  // "robomimic"
  bool (*claims)(const std::string& path) = nullptr;
  Episode (*open)(const std::string& path, const EpisodeOptions& options) = nullptr;
};

// The formats OpenEpisode asks, in order: those added, in the order added, then the built-in TUM folder (rgb.txt and
// depth.txt, no rig.yaml) and the P4D folder (any folder).
class EpisodeFormats {
 public:
  EpisodeFormats();
  // Adds `format` before the built-in ones; a format of the same name is replaced where it stands (adding twice is
  // harmless).
  void Add(const EpisodeFormat& format);
  // The formats' names in the order they are asked.
  std::vector<std::string> Names() const;
  // Opens `path` by the first format that claims it; InputError "<path>: episode: expected an episode folder, found
  // no such folder" when none does. The options are not checked here (OpenEpisode does).
  Episode Open(const std::string& path, const EpisodeOptions& options) const;

 private:
  std::vector<EpisodeFormat> added_, built_in_;
};

// The formats OpenEpisode uses: the built-in ones and those the program registered.
EpisodeFormats& RegisteredEpisodeFormats();

// Makes OpenEpisode read `format`: called by a program at start-up, before it opens episodes (the p4d binary
// registers RobomimicEpisodeFormat(), geometry/robomimic/robomimic_episode.h, then RosbagEpisodeFormat(),
// geometry/rosbag/rosbag_import.h), so that only the programs that read such files link HDF5 or ROS.
void RegisterEpisodeFormat(const EpisodeFormat& format);

struct RgbdFrame {
  DepthImage depth;
  ColorImage color;
  LabelImage mask;  // empty (0 x 0) when the camera has no mask for this frame
};

// Decodes one camera's frame and checks it: depth, colour and mask must have the rig camera's size. Throws
// InputError naming the image file otherwise.
RgbdFrame LoadFrame(const Episode& episode, int camera, int frame_index);

// One part of a frame, without decoding the others (checked like LoadFrame).
DepthImage LoadFrameDepth(const Episode& episode, int camera, int frame_index);
ColorImage LoadFrameColor(const Episode& episode, int camera, int frame_index);
GreyImage LoadFrameGrey(const Episode& episode, int camera, int frame_index);  // luma (JPEG: the decoded Y)

// The frame's depth for error messages: its depth file, or "FILE.hdf5: DATASET[frame]".
std::string FrameDepthName(const Episode& episode, int camera, int frame_index);

// Images of one camera's frame that a pass reads: what a read-ahead decodes for it (geometry/read_ahead.h).
struct FrameRead {
  int camera = 0;
  int frame_index = 0;
  bool depth = true;
  bool color = false;
  bool mask = false;  // when the camera has a mask file for the frame
};

// Decodes the images `read` names into the episode's frame cache unless they are there or being decoded
// (FrameCache::Prefetch): the pixels and checks of LoadFrame. False when a read-ahead should stop: the episode has
// no frame cache or is read through a FrameSource (its readers are not made for two threads), or an image was not
// stored (the cache's budget) or could not be decoded (the pass then decodes it and reports the error).
bool PrefetchFrame(const Episode& episode, const FrameRead& read);

}  // namespace p4d
