// A depth sensor's noise model, sigma(z) = sqrt(floor^2 + (at_1m z^2)^2), and its fit to the depth changes of still
// surfaces between frames (used by the tracker's visibility margins and by segmentation's foreground margins).
#pragma once

#include <cmath>
#include <vector>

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

// The noise model fitted to still pixels' changes between two frames: sigma(z)^2 = floor^2 + (at_1m z^2)^2 through
// the median change of each 25 cm depth bin (of at least 100 changes; each bin weighted alike, by its relative error),
// both terms >= 0, scaled from a frame difference's median to one frame's deviation (x 1.4826 / sqrt(2)). With fewer
// than two bins, or bins less than 1.5 x apart in depth, the z^2 term alone (the median of |dz| / z^2). Zero for
// no changes.
DepthNoise FitDepthNoise(std::vector<StillChange> changes);

}  // namespace p4d
