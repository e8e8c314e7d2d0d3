// Internal to segmentation (geometry/segment/segment.h): the background of a fixed camera. It sees the static
// scene most of the time, so per pixel a high quantile of the depths it records over the episode is the
// background's depth, and a pixel clearly in front of it is foreground. (A moving camera's background:
// moving_background.h.)
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/segment/segment.h"

namespace p4d::segment {

// Per pixel, the `quantile` of its valid (non-zero) depths in `samples` (depth images of the same size, in depth
// units), times depth_scale_m: metres, 0 where it never had depth.
std::vector<double> DepthQuantile(const std::vector<std::vector<uint16_t>>& samples, double quantile,
                                  double depth_scale_m);

// The frame index of model frame k of `model_frames` spread evenly over `frames`.
int ModelFrame(int k, int frames, int model_frames);

// Camera c's background depth per pixel (v * width + u), metres, 0 where it never had depth: DepthQuantile of
// options.background_quantile over `model_frames` frames spread evenly over the episode (one progress step each).
std::vector<double> BackgroundDepth(const Episode& episode, int c, const SegmentOptions& options, int model_frames,
                                    Progress* progress);

// The depth below which a pixel is foreground in front of background depth `background_m` (0 = none: the pixel
// had no depth before, so anything that appears there is in front of it): background_m - margin_m - margin_rel x
// background_m, or infinity.
inline double FixedForegroundLimit(double background_m, const SegmentOptions& options) {
  return background_m > 0 ? background_m - options.margin_m - options.margin_rel * background_m
                          : std::numeric_limits<double>::infinity();
}

}  // namespace p4d::segment
