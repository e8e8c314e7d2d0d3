// Foreground masks from depth alone (`p4d segment`), for episodes without external masks (SAM and the like).
//
// A fixed camera sees the static scene most of the time: per pixel, a high quantile of the depths it records over
// the episode is the background's depth. A pixel whose depth lies clearly in front of that background is
// foreground — the robot and what it moves. Small specks are removed by a morphological opening. Masks are written
// in the episode layout (<out>/<camera>/mask/<frame>.png, 0 background, 1 foreground), so writing them into the
// episode itself (`-o EPISODE`) gives the tracker its foreground share. Moving cameras are refused: their
// background is not a per-pixel constant.
// Memory: the model keeps up to `max_model_frames` depth images per camera (16-bit), sampled evenly.
#pragma once

#include <string>
#include <vector>

#include "core/progress.h"
#include "geometry/episode.h"

namespace p4d {

struct SegmentOptions {
  double background_quantile = 0.9;  // quantile of a pixel's valid depths taken as its background depth, (0, 1]
  double margin_m = 0.02;            // foreground: depth in front of the background by more than margin_m ...
  double margin_rel = 0.01;          // ... + margin_rel x background depth
  int max_model_frames = 100;        // depth images per camera used for the background model, [1, 10000]
  int opening_px = 1;                // radius of the morphological opening that removes specks, pixels, [0, 10]
  void Check() const;
};

struct SegmentSummary {
  std::vector<std::string> cameras;
  std::vector<double> foreground_fraction;  // per camera, over all frames and pixels
  std::vector<double> background_valid_fraction;  // per camera: pixels with a background depth
  int frames = 0;
  int model_frames = 0;
};

// Writes the masks under `out_folder`. Throws InputError for a moving camera, or when the episode already has
// masks in `out_folder` (they are never overwritten).
SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, const std::string& out_folder,
                          Progress* progress);

}  // namespace p4d
