#include "tracks/metrics.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "core/error.h"

namespace p4d {

void EvalOptions::Check() const { CheckFields(*this, "EvalOptions"); }

namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  const size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + middle));  // numpy's even median
}

// The metrics over pairs given positions, visibilities and a per-pair base threshold (the δ = 1 threshold).
template <typename Threshold>
TrackMetrics Score(const std::vector<Eigen::Vector3d>& gt, const std::vector<Eigen::Vector3d>& pred,
                   const std::vector<uint8_t>& gt_visible, const std::vector<uint8_t>& pred_visible,
                   const std::array<double, 5>& multipliers, const Threshold& base_threshold, double scale) {
  TrackMetrics metrics;
  metrics.scale = scale;
  metrics.pairs = static_cast<int64_t>(gt.size());
  int64_t agree = 0;
  for (size_t i = 0; i < gt.size(); ++i) {
    agree += (gt_visible[i] != 0) == (pred_visible[i] != 0);
    metrics.gt_visible += gt_visible[i] != 0;
    metrics.pred_visible += pred_visible[i] != 0;
  }
  metrics.occlusion_accuracy = metrics.pairs > 0 ? static_cast<double>(agree) / metrics.pairs : 0;
  for (size_t k = 0; k < multipliers.size(); ++k) {
    int64_t correct = 0, true_positives = 0, false_positives = 0;
    for (size_t i = 0; i < gt.size(); ++i) {
      const double threshold = multipliers[k] * base_threshold(i);
      const bool within = (scale * pred[i] - gt[i]).squaredNorm() < threshold * threshold;
      const bool visible = gt_visible[i] != 0, predicted = pred_visible[i] != 0;
      correct += within && visible;
      true_positives += within && visible && predicted;
      false_positives += predicted && (!visible || !within);
    }
    metrics.pts_within[k] = metrics.gt_visible > 0 ? static_cast<double>(correct) / metrics.gt_visible : 0;
    const int64_t denominator = metrics.gt_visible + false_positives;
    metrics.jaccard[k] = denominator > 0 ? static_cast<double>(true_positives) / denominator : 0;
  }
  for (size_t k = 0; k < multipliers.size(); ++k) {
    metrics.average_pts_within += metrics.pts_within[k] / multipliers.size();
    metrics.average_jaccard += metrics.jaccard[k] / multipliers.size();
  }
  return metrics;
}

}  // namespace

namespace {
EvalResult RunEvalAllPoints(const Tracks& ground_truth, const Tracks& prediction, const Rig& rig,
                            const EvalOptions& options);
}  // namespace

TrackMetrics CameraMean(const std::vector<TrackMetrics>& per_camera) {
  TrackMetrics mean;
  if (per_camera.empty()) return mean;
  const double k = 1.0 / per_camera.size();
  TrackMetrics::VisitFields([&](const char*, auto member, TrackMetrics::Combine combine) {
    for (const TrackMetrics& m : per_camera) {
      auto& into = mean.*member;
      const auto& value = m.*member;
      if constexpr (std::is_same_v<std::decay_t<decltype(value)>, double>) {
        if (combine == TrackMetrics::Combine::kMean) into += k * value;
      } else if constexpr (std::is_same_v<std::decay_t<decltype(value)>, int64_t>) {
        if (combine == TrackMetrics::Combine::kSum) into += value;
      } else {  // per threshold
        if (combine != TrackMetrics::Combine::kMean) continue;
        for (size_t j = 0; j < value.size(); ++j) into[j] += k * value[j];
      }
    }
  });
  return mean;
}

EvalResult RunEval(const Tracks& ground_truth, const Tracks& prediction, const Rig& rig, const EvalOptions& options) {
  options.Check();
  if (options.points == PointSubset::kAll) {
    EvalResult result = RunEvalAllPoints(ground_truth, prediction, rig, options);
    result.points_scored = ground_truth.num_points;
    return result;
  }
  if (prediction.num_points != ground_truth.num_points) {
    return RunEvalAllPoints(ground_truth, prediction, rig, options);  // the shape error
  }
  std::vector<int> selected;
  for (int n = 0; n < ground_truth.num_points; ++n) {
    bool in = false;
    for (int t = 0; t < ground_truth.num_frames && !in; ++t) {
      in = options.points == PointSubset::kMoving
               ? (ground_truth.point(t, n) - ground_truth.point(0, n)).norm() > options.moving_threshold_m
               : !ground_truth.is_visible(t, n);
    }
    if (in) selected.push_back(n);
  }
  if (selected.empty()) {
    const std::string subset = ChoiceName(kPointSubsetChoices, options.points);
    throw InputError("ground truth", "points", "some " + subset + " points", "none");
  }
  EvalResult result =
      RunEvalAllPoints(SelectPoints(ground_truth, selected), SelectPoints(prediction, selected), rig, options);
  result.points_scored = static_cast<int>(selected.size());
  return result;
}

namespace {
EvalResult RunEvalAllPoints(const Tracks& ground_truth, const Tracks& prediction, const Rig& rig,
                            const EvalOptions& options) {
  if (prediction.num_points != ground_truth.num_points || prediction.num_frames != ground_truth.num_frames) {
    throw InputError("prediction", "shape",
                     "the ground truth's " + std::to_string(ground_truth.num_frames) + " frames x " +
                         std::to_string(ground_truth.num_points) + " points",
                     std::to_string(prediction.num_frames) + " x " + std::to_string(prediction.num_points));
  }
  const int t_count = ground_truth.num_frames, n_count = ground_truth.num_points;
  const size_t pairs = static_cast<size_t>(t_count) * n_count;
  EvalResult result;
  std::vector<std::string> cameras = options.cameras;
  if (cameras.empty()) cameras = ground_truth.camera_names;
  for (const std::string& name : cameras) {
    const auto gt_index = std::find(ground_truth.camera_names.begin(), ground_truth.camera_names.end(), name);
    if (gt_index == ground_truth.camera_names.end()) {
      throw InputError("ground truth", "visible_per_camera", "visibility for camera '" + name + "'", "none");
    }
    const RigCamera* camera = rig.Find(name);
    if (camera == nullptr) throw InputError("rig", "cameras", "a camera '" + name + "'", "none");
    const size_t c = gt_index - ground_truth.camera_names.begin();
    const auto pred_index = std::find(prediction.camera_names.begin(), prediction.camera_names.end(), name);
    const int pred_camera = static_cast<int>(pred_index - prediction.camera_names.begin());
    const uint8_t* pred_vis = pred_index != prediction.camera_names.end() ? prediction.camera_visibility(pred_camera)
                                                                          : prediction.visible.data();
    std::vector<Eigen::Vector3d> gt(pairs), pred(pairs);
    std::vector<uint8_t> gt_visible(pairs), pred_visible(pred_vis, pred_vis + pairs);
    for (int t = 0; t < t_count; ++t) {
      const int64_t frame = ground_truth.frame_numbers.empty() ? t : ground_truth.frame_numbers[t];
      const Eigen::Isometry3d camera_from_world = camera->WorldFromCamera(frame).inverse();
      for (int n = 0; n < n_count; ++n) {
        const size_t i = static_cast<size_t>(t) * n_count + n;
        gt[i] = camera_from_world * ground_truth.point(t, n).cast<double>();
        pred[i] = camera_from_world * prediction.point(t, n).cast<double>();
        gt_visible[i] = ground_truth.visible_in(c, t, n);
      }
    }
    double scale = 1;
    if (options.scaling == Scaling::kMedian) {
      std::vector<double> gt_norms, pred_norms;
      for (size_t i = 0; i < pairs; ++i) {
        if (!gt_visible[i] || !pred_visible[i]) continue;
        gt_norms.push_back(std::max(1e-6, gt[i].norm()));
        pred_norms.push_back(std::max(1e-6, pred[i].norm()));
      }
      if (!gt_norms.empty()) scale = Median(gt_norms) / Median(pred_norms);
    }
    const double f256 = std::sqrt(camera->intrinsics.fx * camera->intrinsics.fy) * options.short_side_px /
                        std::min(camera->intrinsics.width, camera->intrinsics.height);
    result.cameras.push_back(name);
    result.per_camera.push_back(Score(gt, pred, gt_visible, pred_visible, kTapVidThresholdsPx,
                                      [&](size_t i) { return gt[i].z() / f256; }, scale));
  }
  result.camera_mean = CameraMean(result.per_camera);
  std::vector<Eigen::Vector3d> gt(pairs), pred(pairs);
  for (size_t i = 0; i < pairs; ++i) {
    gt[i] = Eigen::Map<const Eigen::Vector3f>(&ground_truth.points[3 * i]).cast<double>();
    pred[i] = Eigen::Map<const Eigen::Vector3f>(&prediction.points[3 * i]).cast<double>();
  }
  result.world = Score(gt, pred, ground_truth.visible, prediction.visible, kWorldThresholdsM,
                       [](size_t) { return 1.0; }, 1.0);
  return result;
}

}  // namespace

}  // namespace p4d
