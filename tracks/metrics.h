// Scoring predicted tracks against ground truth (`p4d eval`): TAPVid-3D's metrics, and fixed world thresholds.
//
// TAPVid-3D (Koppula et al. 2024; google-deepmind/tapnet, tapvid3d/evaluation/metrics.py), computed per camera in
// that camera's frame, over all (point, frame) pairs of the video:
//  - occlusion accuracy OA: the fraction of pairs whose predicted visibility equals the ground truth's;
//  - for δ in {1, 2, 4, 8, 16} px, a pair is "within" when |pred − gt| < δ · z_gt / sqrt(fx · fy), with the
//    intrinsics rescaled so the image's short side is 256 px (TAPVid's convention); pts_within_δ = within and
//    visible in the ground truth / visible in the ground truth; APD = the mean over δ;
//  - jaccard_δ = TP / (visible in gt + FP), TP = within, visible in gt and predicted visible, FP = predicted
//    visible but occluded in gt or not within; 3D-AJ = the mean over δ.
// Scaling: "none" (our depth is metric) or "median" (predictions scaled by the ratio of the median distances
// from the camera of ground truth and prediction over pairs visible in both, as TAPVid-3D does for methods
// without metric depth; for comparison with published numbers).
// The camera's ground-truth visibility is the tracks' per-camera visibility; the prediction's is its per-camera
// visibility for that camera when it has one, else its overall visibility.
// World metrics: the same pts_within / jaccard / OA with fixed thresholds of 1, 2, 4, 8, 16 cm in the world
// frame, with the overall visibility.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/rig.h"
#include "tracks/tracks.h"

namespace p4d {

struct EvalOptions {
  std::string scaling = "none";        // "none" or "median"
  int short_side_px = 256;             // intrinsics are rescaled to this short side for the thresholds, > 0
  std::vector<std::string> cameras;    // cameras scored; empty = every camera of the ground truth's visibility
  // Which points are scored: "all"; "moving" (the ground truth moves more than moving_threshold_m from its
  // position at frame 0 at some frame); "occluded" (hidden in the ground truth — overall visibility — at some
  // frame).
  std::string points = "all";
  double moving_threshold_m = 0.01;    // metres, > 0
  void Check() const;
};

inline constexpr std::array<double, 5> kTapVidThresholdsPx = {1, 2, 4, 8, 16};
inline constexpr std::array<double, 5> kWorldThresholdsM = {0.01, 0.02, 0.04, 0.08, 0.16};

struct TrackMetrics {
  double occlusion_accuracy = 0;
  std::array<double, 5> pts_within{};  // per threshold
  std::array<double, 5> jaccard{};     // per threshold
  double average_pts_within = 0;       // APD
  double average_jaccard = 0;          // AJ (3D-AJ for the camera metrics)
  double scale = 1;                    // the scale applied to the prediction
  int64_t pairs = 0;                   // (point, frame) pairs scored
  int64_t gt_visible = 0;
  int64_t pred_visible = 0;
};

struct EvalResult {
  std::vector<std::string> cameras;
  std::vector<TrackMetrics> per_camera;  // TAPVid-3D, in each camera's frame
  TrackMetrics camera_mean;              // the mean of the per-camera metrics
  TrackMetrics world;                    // fixed world thresholds (kWorldThresholdsM)
  int points_scored = 0;                 // points in the EvalOptions.points subset
};

// Throws InputError when the two files do not describe the same points (N, T), when the ground truth lacks
// per-camera visibility for a camera asked for, when the rig lacks one of its cameras, or when the subset of
// points is empty.
EvalResult RunEval(const Tracks& ground_truth, const Tracks& prediction, const Rig& rig, const EvalOptions& options);

}  // namespace p4d
