// A depth sensor's noise model, sigma(z) = sqrt(floor^2 + (at_1m z^2)^2), and its fit to the depth changes of still
// surfaces between frames (used by the tracker's visibility margins and by segmentation's foreground margins).
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/camera.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d {

// The z^2 term is the sensor's (structured light and stereo: disparity noise and quantisation); the floor holds
// what does not shrink near the camera, as the error of a moving camera's poses.
struct DepthNoise {
  double floor_m = 0;  // metres
  double at_1m_m = 0;  // sigma of the z^2 term at 1 m, metres

  double Sigma(double z_m) const { return std::hypot(floor_m, at_1m_m * z_m * z_m); }
};

// One still pixel's depth (metres) and its change between two frames (metres).
struct StillChange {
  float depth_m;
  float change_m;
};

// One frame of a camera for AppendStillChanges: its depth, its masks (null: none; pixels off 0 move) and its pose.
struct StillFrame {
  const DepthImage* depth = nullptr;
  const LabelImage* mask = nullptr;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

// Changes above this share of the depth are motion (or edges), not noise.
constexpr double kMaxStillChangeRel = 0.05;

// Appends the depth changes of still pixels between two frames of `camera` (every `stride`-th pixel): each pixel of
// `first` (off the masks) lifted with its pose and depth, moved into `second` with its pose, compared there with the
// depth at the sub-pixel it lands on (bilinear, not across depth edges). With a fixed camera this is the pixel-wise
// change; with a moving one it holds the poses' error too. Changes above kMaxStillChangeRel of the depth are left out.
void AppendStillChanges(const StillFrame& first, const StillFrame& second, const RigCamera& camera,
                        const RayTable& rays, int stride, std::vector<StillChange>* changes);

// The noise model fitted to still pixels' changes between two frames: sigma(z)^2 = floor^2 + (at_1m z^2)^2 through
// the median change of each 25 cm depth bin (of at least 100 changes; each bin weighted alike, by its relative error),
// both terms >= 0, scaled from a frame difference's median to one frame's deviation (x 1.4826 / sqrt(2)). With fewer
// than two bins, or bins less than 1.5 x apart in depth, the z^2 term alone (the median of |dz| / z^2). Zero for
// no changes.
DepthNoise FitDepthNoise(std::vector<StillChange> changes);

}  // namespace p4d
