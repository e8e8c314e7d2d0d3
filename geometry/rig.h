// A rig: the cameras of an episode, their intrinsics, depth scale and poses in the world.
//
// The rig file is YAML (docs/formats.md, format_version 1). World frame: z up, metres. Each camera has either one
// static `world_from_camera` (a fixed, calibrated camera) or a per-frame pose file (a wrist camera, a hand-held
// sequence). Intrinsics are written inline or taken from an OpenCV FileStorage or ROS camera_info YAML file, the
// formats calibration tools already produce.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/camera.h"

namespace p4d {

inline constexpr int kRigFormatVersion = 1;

struct RigCamera {
  std::string name;               // unique within the rig; also the camera's folder name in an episode
  CameraIntrinsics intrinsics;
  double depth_scale_m = 0.001;   // metres per depth unit of the 16-bit depth images, > 0
  // Exactly one of the two is set: a static pose, or per-frame poses keyed by frame number.
  std::optional<Eigen::Isometry3d> static_world_from_camera;
  std::map<int64_t, Eigen::Isometry3d> world_from_camera_per_frame;
  // Where the per-frame poses live, relative to the rig file's folder (written back by WriteRig).
  std::string poses_file;
  // The pose file's path as ReadRig opened it (for messages; empty for rigs made in memory).
  std::string poses_path;

  bool is_moving() const { return !static_world_from_camera.has_value(); }
  // The camera pose at `frame`. Throws InputError naming the poses file when a moving camera has no pose there.
  Eigen::Isometry3d WorldFromCamera(int64_t frame) const;
};

struct Rig {
  std::vector<RigCamera> cameras;
  // Null when no camera has that name.
  const RigCamera* Find(const std::string& name) const;
};

// Reads a rig file. Throws InputError("<path>: cameras[1].fx: expected a positive focal length in pixels, found -3")
// for a missing file, a missing or wrongly typed field, an unknown format_version, non-rigid poses, duplicate
// camera names, or invalid intrinsics. Relative paths inside (intrinsics_file, world_from_camera_file) are
// resolved against the rig file's folder.
Rig ReadRig(const std::string& path);

// Writes the rig file (atomically) and, for moving cameras, their pose files next to it. Doubles are written
// with 17 significant digits so that ReadRig(WriteRig(rig)) is exact.
void WriteRig(const Rig& rig, const std::string& path);

// The rig as YAML text with per-frame poses left as file references: what the tracks file stores as metadata.
std::string RigToYaml(const Rig& rig);

// Per-frame pose file: one line per frame, "frame tx ty tz qx qy qz qw" (world_from_camera; '#' starts a
// comment). Throws InputError naming the file and line.
std::map<int64_t, Eigen::Isometry3d> ReadPoseFile(const std::string& path);
void WritePoseFile(const std::map<int64_t, Eigen::Isometry3d>& world_from_camera, const std::string& path);

// Intrinsics files of other tools. ReadIntrinsicsFile tells the two formats apart: OpenCV FileStorage files start
// with "%YAML:1.0" (keys image_width, image_height, camera_matrix, distortion_coefficients); anything else is
// read as ROS camera_info YAML (image_width, image_height, camera_matrix.data, distortion_model,
// distortion_coefficients.data).
CameraIntrinsics ReadIntrinsicsFile(const std::string& path);
void WriteOpenCvIntrinsics(const CameraIntrinsics& intrinsics, const std::string& path);
void WriteRosCameraInfo(const CameraIntrinsics& intrinsics, const std::string& camera_name, const std::string& path);

}  // namespace p4d
