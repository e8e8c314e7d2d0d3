// ROS bags (ROS 1: rosbag record of a realsense-ros camera, RealSense Viewer .bag files, other RGB-D drivers; ROS 2:
// rosbag2 folders of MCAP or sqlite3 files, geometry/rosbag2/) as P4D episodes: `p4d import rosbag BAG... -o EPISODE`
// (docs/formats.md, "ROS bags"). Both decode their messages into the same structs (bag_reader.h), so that all below
// is one code path.
//
// The cameras come from the bag's topics (RosbagLayout: realsense-ros and RealSense Viewer layouts automatically,
// others from --topics), intrinsics and distortion from camera_info, depth in 16UC1 / mono16 (sensor units) or
// 32FC1 (metres), raw or through the `compressed` / `compressedDepth` transports. Depth registered to colour is used
// as it is (realsense-ros aligned_depth_to_color); other depth is reprojected into the colour camera with the
// depth-to-colour transform from /tf_static (or the Viewer's stream extrinsics), and the summary says so. Colour
// frames of the first camera set the episode's clock: each frame takes every camera's nearest colour and depth image
// within the sync tolerance, and frames without them are dropped and counted. Several cameras make one rig, posed
// from /tf_static when their frames are connected there (else each at the identity: run p4d calibrate). Joint states
// become proprio.csv. ROS's own libraries (rosbag_storage, sensor_msgs) read ROS 1 bags, geometry/rosbag2/ ROS 2
// recordings: no ROS installation is needed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/image.h"
#include "geometry/rosbag/bag_layout.h"

namespace p4d {

struct RosbagImportOptions {
  double sync_tolerance_ms = 20;  // colour-depth and camera-camera pairing tolerance, milliseconds
  double depth_scale_m = 0.001;   // metres per unit of the written 16-bit depth (32FC1 input is converted to it)
  std::string joint_states_topic = "/joint_states";  // sensor_msgs/JointState into proprio.csv; "" = none
  double joint_tolerance_ms = 50;  // a frame's joint state is the nearest one within this, milliseconds
  int max_frames = 0;              // import at most this many frames (the first ones); 0 = all
  PngOptions png;                  // the zlib level of the PNGs written (images that arrived as PNG/JPEG are kept)
  bool skip_missing_splits = false;  // ROS 2: read the splits of metadata.yaml that are there (count the others)

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"sync_tolerance_ms", &sync_tolerance_ms,
                        "Colour-depth and camera-camera pairing tolerance, milliseconds, in (0, 1000]",
                        AboveUpTo(0, 1000)});
    visit(Field<double>{"depth_scale_m", &depth_scale_m,
                        "Metres per unit of the written 16-bit depth PNGs, in (0, 0.1]; 16-bit input keeps its "
                        "own unit (camera_info-less mm, or the Viewer's Depth Units)",
                        AboveUpTo(0, 0.1)});
    visit(Field<std::string>{"joint_states_topic", &joint_states_topic,
                             "sensor_msgs/JointState topic written as proprio.csv (\"\" = none)"});
    visit(Field<double>{"joint_tolerance_ms", &joint_tolerance_ms,
                        "A frame's joint state is the nearest within this, milliseconds, in (0, 10000]",
                        AboveUpTo(0, 10000)});
    visit(Field<int>{"max_frames", &max_frames, "Import at most this many frames, >= 0 (0 = all)",
                     AtLeast(0, "0 = all")});
    png.VisitFields(visit);
    visit(Field<bool>{"skip_missing_splits", &skip_missing_splits,
                      "ROS 2 recordings: skip the files metadata.yaml lists that are missing (counted) instead of "
                      "refusing the recording"});
  }
  // Throws InputError "RosbagImportOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

struct RosbagImportInput {
  // ROS 1 bags read as one recording (topics may be split across bags), or one ROS 2 recording (a rosbag2 folder
  // with metadata.yaml, a .mcap or a .db3 file).
  std::vector<std::string> bags;
  std::vector<BagCameraTopics> cameras;  // empty: DetectBagCameras
  std::string output;                    // the episode folder written
};

struct BagCameraSummary {
  std::string name;
  std::string color_topic, depth_topic;
  std::string color_encoding, depth_encoding;  // "rgb8", "jpeg", "16UC1", "32FC1 compressedDepth", ...
  std::string registration;                    // "aligned (...)" or "reprojected with ... from /tf_static"
  std::string extrinsics;                      // where world_from_camera came from
  int64_t color_messages = 0, depth_messages = 0;
  int64_t color_unpaired = 0;      // colour images of this camera no frame used
  int64_t depth_unpaired = 0;      // depth images no frame used
  int64_t depth_out_of_range = 0;  // depth pixels beyond the 16-bit range of depth_scale_m (written as 0)
  double max_sync_offset_ms = 0;   // the largest colour-depth / colour-colour offset used
};

struct RosbagImportSummary {
  std::string storage;             // "ROS 1 bag", "rosbag2 mcap", "rosbag2 sqlite3"
  std::vector<std::string> files;  // the files read (a ROS 2 recording's splits)
  std::vector<std::string> missing_splits;  // splits metadata.yaml lists that were skipped (skip_missing_splits)
  int64_t cut_short_bytes = 0;     // bytes of a record cut short at the end of an MCAP file without summary (lost)
  std::string layout;  // "realsense-ros", "realsense-viewer", "--topics"
  int64_t frames = 0;
  int64_t reference_frames_dropped = 0;  // first-camera colour images with another image missing within tolerance
  int64_t joint_state_messages = 0;
  int64_t frames_without_joint_state = 0;  // frames whose proprio row repeats the nearest state beyond tolerance
  std::vector<std::string> joint_names;
  std::vector<BagCameraSummary> cameras;
  int64_t frames_kept = 0;  // frames found complete from an interrupted run and not rewritten
};

// Writes the episode: rig.yaml (last), <camera>/rgb|depth/NNNNNN.png, timestamps.txt (header stamps, seconds),
// proprio.csv. Resumable: a folder holding an interrupted import of the same bags and options keeps its written
// frames (.p4d_import). InputError naming the bag and topic for a missing topic, camera_info or transform, an
// unknown encoding, a truncated or unindexed bag, or no frame at all.
RosbagImportSummary RunRosbagImport(const RosbagImportInput& input, const RosbagImportOptions& options,
                                    Progress* progress);

// One camera's first `num_frames` frames of `episode` (of depth registered to colour) as a realsense-ros bag:
// /<camera>/color/image_raw in rgb8, /<camera>/aligned_depth_to_color/image_raw in 32FC1 metres, both camera_infos,
// header stamps the episode's timestamps (after 1.7e9 s when they start near 0; else 30 fps): the raw recording
// `p4d bench import` imports, and the tests'. InputError for a camera or frame count the episode lacks, or an
// unwritable path.
void WriteRawRgbdBag(const Episode& episode, int camera, int num_frames, const std::string& path);

// The same recording as a single MCAP file as rosbag2 writes it (the same topics, CDR messages, chunks of
// `compression` "", "zstd" or "lz4"): the ROS 2 side of `p4d bench import` and of the tests.
void WriteRawRgbdMcap(const Episode& episode, int camera, int num_frames, const std::string& path,
                      const std::string& compression);

// Whether `path` is a ROS 2 recording (a folder with metadata.yaml, a .mcap or .db3 file, or their .zstd).
bool IsRos2Recording(const std::string& path);

// What `p4d info` lists of a recording (ROS 1 bags or a ROS 2 recording), like `ros2 bag info`: storage, files,
// compression, each topic's type and message count, the time span. InputError for a recording that cannot be read.
std::string DescribeRecording(const std::vector<std::string>& paths);

// The format "rosbag" of RegisterEpisodeFormat: OpenEpisode reads a `.bag` file or a ROS 2 recording (a .mcap or
// .db3 file, their .zstd, or a folder with metadata.yaml and no rig.yaml) as an episode straight from the bag (layout
// "rosbag" or "rosbag2": the cameras of its realsense-ros or Viewer layout, frames paired as RunRosbagImport pairs
// them with EpisodeOptions' rosbag_sync_tolerance_ms, images decoded when a stage loads them; no files written).
// Registered by the p4d binary.
EpisodeFormat RosbagEpisodeFormat();

}  // namespace p4d
