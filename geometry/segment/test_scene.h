// Test helpers of the segmentation steps' unit tests: a small pinhole camera, an in-memory episode of one fixed
// camera, and a depth image of a fronto-parallel wall.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "geometry/camera.h"
#include "geometry/episode.h"
#include "geometry/image.h"
#include "geometry/test_camera.h"

namespace p4d::segment::fixture {

inline CameraIntrinsics SmallIntrinsics() { return ::p4d::testing::CentredPinhole(32, 24, 40); }

// One fixed camera "cam0" at the world origin looking along +z (depth in millimetres), frames 0..num_frames-1;
// no files: the steps under test take their depth images from the caller.
inline Episode OneCameraEpisode(int num_frames = 1) {
  Episode episode;
  RigCamera camera;
  camera.name = "cam0";
  camera.intrinsics = SmallIntrinsics();
  camera.static_world_from_camera = Eigen::Isometry3d::Identity();
  episode.rig.cameras.push_back(camera);
  for (int f = 0; f < num_frames; ++f) episode.frames.push_back(f);
  return episode;
}

// A wall at `depth_mm` filling a width x height depth image.
inline DepthImage WallDepth(const CameraIntrinsics& k, uint16_t depth_mm) {
  DepthImage depth;
  depth.width = k.width;
  depth.height = k.height;
  depth.data.assign(static_cast<size_t>(k.width) * k.height, depth_mm);
  return depth;
}

}  // namespace p4d::segment::fixture
