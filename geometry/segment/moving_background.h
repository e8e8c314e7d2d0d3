// Internal to segmentation: the static scene's depth as a moving camera would see it at any frame. A fixed camera's
// background is a per-pixel quantile of its depths over the episode; a moving camera's pixels see different
// surfaces every frame, so its reference frames (spread over the episode) are lifted to the world with their poses
// and projected into the frame's view instead: per cell a low quantile of the references' depths (other viewpoints
// see past near surfaces, so a high one would put the far side of the scene under them; a body that passed through
// a few references is skipped), then the nearest of those within a window (so that the poses' error, pixels on
// real recordings, does not put a depth edge's far side under its near side). A pixel clearly in front of that
// background is foreground — the rule of fixed cameras — with a margin that grows with the depth noise measured
// between frames and their background. Limit: a body present in most references at the same place (one that moves
// little over the episode) is background.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "geometry/depth_noise.h"
#include "geometry/episode.h"

namespace p4d {

struct MovingBackgroundOptions {
  int reference_frames = 8;  // references spread over the episode
  double quantile = 0.25;    // of the references' depths per cell
  int window_px = 6;         // the nearest background within this radius, pixels
  double min_depth_m = 0.1;
  double max_depth_m = 5.0;
};

class MovingBackground {
 public:
  MovingBackground(const Episode& episode, int camera, const RayTable& rays, const MovingBackgroundOptions& options);

  // The background depth (metres, 0 = none: no reference saw that part of the scene) for frame index f at half the
  // camera's resolution: cell (u / 2, v / 2) holds pixel (u, v). Without nearest_in_window, the quantile alone.
  cv::Mat At(int f, bool nearest_in_window = true) const;
  // The depth noise between frames and their background (fitted on frames between the first references).
  const DepthNoise& noise() const { return noise_; }

 private:
  const Episode& episode_;
  const int camera_;
  const MovingBackgroundOptions options_;
  std::vector<std::vector<Eigen::Vector3f>> references_;  // world points (every second pixel and row)
  DepthNoise noise_;
};

}  // namespace p4d
