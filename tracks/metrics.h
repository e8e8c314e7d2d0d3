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
// Scaling: none (our depth is metric) or median (predictions scaled by the ratio of the median distances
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

#include "core/options.h"
#include "geometry/rig.h"
#include "tracks/tracks.h"

namespace p4d {

// How predictions are scaled before scoring: kNone = as they are (our depth is metric); kMedian = by the ratio of
// the median distances from the camera of ground truth and prediction (TAPVid-3D's default).
enum class Scaling { kNone, kMedian };

inline const std::vector<Choice<Scaling>> kScalingChoices = {{"none", Scaling::kNone}, {"median", Scaling::kMedian}};

// Which points are scored: kAll; kMoving = the ground truth moves more than EvalOptions.moving_threshold_m from its
// position at frame 0 at some frame; kOccluded = hidden in the ground truth (overall visibility) at some frame.
enum class PointSubset { kAll, kMoving, kOccluded };

inline const std::vector<Choice<PointSubset>> kPointSubsetChoices = {
    {"all", PointSubset::kAll}, {"moving", PointSubset::kMoving}, {"occluded", PointSubset::kOccluded}};

struct EvalOptions {
  Scaling scaling = Scaling::kNone;
  int short_side_px = 256;
  std::vector<std::string> cameras;  // empty = every camera of the ground truth's visibility
  PointSubset points = PointSubset::kAll;
  double moving_threshold_m = 0.01;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(EnumField<Scaling>{"scaling", &scaling, "Scaling: none (metric depth) or median (TAPVid-3D's default)",
                             kScalingChoices});
    visit(Field<int>{"short_side_px", &short_side_px,
                     "Intrinsics rescaled to this image short side for the thresholds, pixels, > 0", Above(0)});
    visit(Field<std::vector<std::string>>{"cameras", &cameras, "Cameras scored (default: all)"});
    visit(EnumField<PointSubset>{"points", &points,
                                 "Points scored: all, moving (ground truth moves more than --moving-threshold-m) or "
                                 "occluded (hidden in the ground truth at some frame)",
                                 kPointSubsetChoices});
    visit(Field<double>{"moving_threshold_m", &moving_threshold_m,
                        "Moving: farther than this from frame 0, metres, > 0", Above(0)});
  }
  // Throws InputError "EvalOptions.<field> = <value> (<rule>)" for a value out of range.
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

  // How the camera mean combines a field over the cameras: the mean (of a number, or per threshold), the sum (of a
  // count), or not at all (the mean keeps the default).
  enum class Combine { kMean, kSum, kNone };
  // The fields with their names (the eval JSON's keys) and how the camera mean combines them: visit(name, member
  // pointer, Combine) for each, in the JSON's order.
  template <typename Visit>
  static void VisitFields(Visit&& visit) {
    visit("occlusion_accuracy", &TrackMetrics::occlusion_accuracy, Combine::kMean);
    visit("pts_within", &TrackMetrics::pts_within, Combine::kMean);
    visit("jaccard", &TrackMetrics::jaccard, Combine::kMean);
    visit("average_pts_within", &TrackMetrics::average_pts_within, Combine::kMean);
    visit("average_jaccard", &TrackMetrics::average_jaccard, Combine::kMean);
    visit("scale", &TrackMetrics::scale, Combine::kNone);
    visit("pairs", &TrackMetrics::pairs, Combine::kSum);
    visit("gt_visible", &TrackMetrics::gt_visible, Combine::kSum);
    visit("pred_visible", &TrackMetrics::pred_visible, Combine::kSum);
  }
};

// The mean of per-camera metrics: each field as TrackMetrics::VisitFields says (an empty list: all defaults).
TrackMetrics CameraMean(const std::vector<TrackMetrics>& per_camera);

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
