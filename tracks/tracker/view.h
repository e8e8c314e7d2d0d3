// Internal to the tracker (tracks/tracker/): one camera's frame as the tracker holds it, and the depth lookups
// every stage shares. Included by the tracker's .cc files and unit tests only (OpenCV types).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "geometry/episode.h"
#include "geometry/image.h"

namespace p4d::tracker {

using Vec3 = Eigen::Vector3d;

struct View {
  cv::Mat grey;      // 8-bit
  DepthImage depth;
  LabelImage mask;   // empty without masks
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  double depth_scale_m = 0;

  double depth_m(int u, int v) const { return depth.at(u, v) * depth_scale_m; }
  bool inside(int u, int v) const { return u >= 0 && v >= 0 && u < depth.width && v < depth.height; }
};

// Camera `camera` at frame index `frame_index`, decoded. Throws InputError naming the depth file when its depth is
// all zero.
View LoadView(const Episode& episode, int camera, int frame_index);

// Depth (metres) at pixel (u, v) of its 3 x 3 neighbourhood nearest `expected_m` (or the centre's when there is no
// expectation, expected_m <= 0); 0 when none is valid. Also reports whether the neighbourhood straddles a depth
// edge (its depth range above edge_jump_rel x its nearest depth).
double DepthNear(const View& view, int u, int v, double expected_m, double edge_jump_rel, bool* on_edge);

// The mask value at the pixel nearest (x, y); -1 without masks or outside the image.
int MaskAt(const View& view, double x, double y);

// One camera's depth-and-mask data for the registration of parts.
struct RegistrationView {
  const View* view;
  const CameraIntrinsics* intrinsics;
  const RayTable* rays;
};

// Point of pixel (u, v) in world, false without depth (or where the ray table has no ray).
bool LiftPixel(const RegistrationView& r, int u, int v, Vec3* world);

}  // namespace p4d::tracker
