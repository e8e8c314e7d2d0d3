// 3D point tracks: N surface points followed over T frames, in world metres, with per-frame visibility.
//
// This is the data that every later stage produces or consumes: the simulator's ground truth, the tracker's
// output, the evaluation, the exports and the training windows. The file format is HDF5 (tracks_io.h,
// docs/formats.md). Arrays are row-major and stored flat so that they map 1:1 onto the HDF5 datasets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace p4d {

inline constexpr int kTracksFormatVersion = 1;

// Per-point semantic label codes, stored as uint8 in the tracks file.
enum class PointLabel : uint8_t {
  kUnknown = 0,     // not labelled
  kBackground = 1,  // static scene: table, walls, fixtures
  kRobot = 2,       // the robot (arm, gripper)
  kObject = 3,      // manipulated or movable objects
};
const char* PointLabelName(PointLabel label);

// Provenance stored as attributes of the tracks file.
struct TracksMetadata {
  std::string tool_version;  // P4D version that wrote the file
  std::string command_line;  // the command that produced the tracks
  std::string options_json;  // the options of the producing stage, JSON
  std::string rig_yaml;      // the rig the tracks were made with (rig file text), may be empty
  std::string episode;       // path or name of the source episode, may be empty
  // True when the positions of hidden points are as exact as those of visible ones (simulation and synthetic
  // ground truth follow every point); false for a tracker's estimates. File attribute hidden_positions.
  bool hidden_positions_exact = false;
};

struct Tracks {
  int num_frames = 0;  // T
  int num_points = 0;  // N
  std::vector<float> points;            // [T, N, 3] world metres
  std::vector<uint8_t> visible;         // [T, N] 1 = visible in at least one camera
  std::vector<int32_t> query_frame;     // [N] frame index at which each point was initialised
  std::vector<uint8_t> label;           // [N] PointLabel codes
  // Optional per-camera visibility [C, T, N] with C = camera_names.size(); both empty when absent.
  std::vector<std::string> camera_names;
  std::vector<uint8_t> visible_per_camera;
  // Optional [T] episode frame numbers of each track frame (empty = 0..T-1) and [T] timestamps in seconds.
  std::vector<int64_t> frame_numbers;
  std::vector<double> timestamps_s;
  TracksMetadata metadata;

  // Allocates zeroed arrays for T frames and N points (labels kUnknown, query frame 0).
  static Tracks Zeros(int num_frames, int num_points);

  Eigen::Map<Eigen::Vector3f> point(int t, int n) { return Eigen::Map<Eigen::Vector3f>(&points[Index3(t, n)]); }
  Eigen::Map<const Eigen::Vector3f> point(int t, int n) const {
    return Eigen::Map<const Eigen::Vector3f>(&points[Index3(t, n)]);
  }
  bool is_visible(int t, int n) const { return visible[static_cast<size_t>(t) * num_points + n] != 0; }
  // Per-camera visibility of point n at frame t in camera c (an index into camera_names); visible_per_camera
  // must be present.
  uint8_t& visible_in(int c, int t, int n) { return visible_per_camera[IndexCTN(c, t, n)]; }
  uint8_t visible_in(int c, int t, int n) const { return visible_per_camera[IndexCTN(c, t, n)]; }
  bool is_visible_in(int c, int t, int n) const { return visible_per_camera[IndexCTN(c, t, n)] != 0; }
  // Camera c's [T, N] block of visible_per_camera.
  const uint8_t* camera_visibility(int c) const { return &visible_per_camera[IndexCTN(c, 0, 0)]; }

  // Checks shapes and values: every array has the size its shape implies, points are finite, visibility is 0/1,
  // query frames in [0, T), labels known codes. Throws InputError("<where>: <dataset>: expected ..., found ...").
  void Check(const std::string& where) const;

 private:
  size_t Index3(int t, int n) const { return 3 * (static_cast<size_t>(t) * num_points + n); }
  size_t IndexCTN(int c, int t, int n) const {
    return (static_cast<size_t>(c) * num_frames + t) * num_points + n;
  }
};

// The tracks `indices` (in that order) of `tracks`, with every per-point array and the metadata.
Tracks SelectPoints(const Tracks& tracks, const std::vector<int>& indices);

}  // namespace p4d
