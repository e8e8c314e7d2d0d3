#include "tracks/tracker/follow.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "tracks/tracker/part_fit.h"

namespace p4d::tracker {
namespace {

// DIS "medium" (21 ms per 640 x 480 frame on one core; "fast", 4 ms, lost 10 points of 3D-AJ on the moving-scene
// benchmark: its flow is too smooth to follow small textured patches).
constexpr int kFlowPreset = cv::DISOpticalFlow::PRESET_MEDIUM;
// The texture window (the structure tensor's block, pixels) and its Sobel aperture.
constexpr int kTextureWindowPx = 15;
constexpr int kTextureSobelAperture = 3;
// The backward check: Lucas-Kanade with a wide window (9 / 15 / 21 px: moving-scene benchmark 58.7 / 60.5 / 62.3
// 3D-AJ in the prototype; the dense backward flow it replaces 61.0, at 21 ms per frame), and its termination.
constexpr int kCheckWindowPx = 21;
constexpr int kCheckIterations = 30;
constexpr double kCheckEpsilonPx = 0.01;
constexpr size_t kMinNeighbours = 3;  // a rigid motion needs this many observed neighbours

// The flow field's displacement at (x, y), bilinear; (x, y) inside the field.
cv::Point2f SampleFlow(const cv::Mat& flow, const cv::Point2f& at) {
  const float x = std::clamp(at.x, 0.f, flow.cols - 1.001f), y = std::clamp(at.y, 0.f, flow.rows - 1.001f);
  const int u = static_cast<int>(x), v = static_cast<int>(y);
  const float a = x - u, b = y - v;
  const cv::Vec2f d = (1 - a) * (1 - b) * flow.at<cv::Vec2f>(v, u) + a * (1 - b) * flow.at<cv::Vec2f>(v, u + 1) +
                      (1 - a) * b * flow.at<cv::Vec2f>(v + 1, u) + a * b * flow.at<cv::Vec2f>(v + 1, u + 1);
  return {d[0], d[1]};
}

bool Inside(const cv::Mat& image, const cv::Point2f& p) {
  return p.x >= 0 && p.y >= 0 && p.x <= image.cols - 1 && p.y <= image.rows - 1;
}

}  // namespace

FollowFlow ComputeFollowFlow(const cv::Mat& current, const cv::Mat& upcoming) {
  FollowFlow flow;
  cv::DISOpticalFlow::create(kFlowPreset)->calc(current, upcoming, flow.forward);
  cv::cornerMinEigenVal(current, flow.texture, kTextureWindowPx, kTextureSobelAperture);
  return flow;
}

std::vector<bool> FollowPixels(const FollowFlow& flow, const cv::Mat& current, const cv::Mat& upcoming,
                               const std::vector<cv::Point2f>& from, double min_texture, double max_fb_error_px,
                               int lk_levels, std::vector<cv::Point2f>* to) {
  std::vector<bool> landed(from.size(), false);
  to->assign(from.size(), cv::Point2f(-1, -1));
  std::vector<cv::Point2f> starts, ends, back;
  std::vector<size_t> which;
  for (size_t j = 0; j < from.size(); ++j) {
    if (!Inside(flow.forward, from[j])) continue;
    const int u = static_cast<int>(std::lround(from[j].x)), v = static_cast<int>(std::lround(from[j].y));
    if (flow.texture.at<float>(v, u) < min_texture) continue;
    const cv::Point2f end = from[j] + SampleFlow(flow.forward, from[j]);
    if (!Inside(flow.forward, end)) continue;
    starts.push_back(from[j]);
    ends.push_back(end);
    which.push_back(j);
  }
  if (which.empty()) return landed;
  back = starts;  // LK back from the landing pixels, starting where they came from
  std::vector<uchar> status;
  std::vector<float> error;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kCheckIterations, kCheckEpsilonPx);
  cv::calcOpticalFlowPyrLK(upcoming, current, ends, back, status, error, cv::Size(kCheckWindowPx, kCheckWindowPx),
                           lk_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t k = 0; k < which.size(); ++k) {
    if (!status[k] || std::hypot(back[k].x - starts[k].x, back[k].y - starts[k].y) > max_fb_error_px) continue;
    landed[which[k]] = true;
    (*to)[which[k]] = ends[k];
  }
  return landed;
}

std::vector<std::vector<int>> NearestInGroup(const std::vector<Vec3>& query_points, const std::vector<int>& group,
                                             int max_candidates) {
  const int n = static_cast<int>(query_points.size());
  std::vector<std::vector<int>> nearest(n);
  std::vector<std::pair<double, int>> by_distance;
  for (int i = 0; i < n; ++i) {
    if (group[i] < 0) continue;
    by_distance.clear();
    for (int j = 0; j < n; ++j) {
      if (j != i && group[j] == group[i]) by_distance.emplace_back((query_points[j] - query_points[i]).squaredNorm(), j);
    }
    const size_t kept = std::min(by_distance.size(), static_cast<size_t>(std::max(max_candidates, 0)));
    std::partial_sort(by_distance.begin(), by_distance.begin() + kept, by_distance.end());
    for (size_t k = 0; k < kept; ++k) nearest[i].push_back(by_distance[k].second);
  }
  return nearest;
}

bool NeighbourMotion(const std::vector<int>& candidates, const std::vector<Vec3>& query_points,
                     const std::vector<Vec3>& current, const std::vector<bool>& observed, int neighbours,
                     double floor_m, double min_spread_m, const Vec3& query_point, Vec3* moved, double* residual_m) {
  std::vector<Vec3> from, to;
  for (int j : candidates) {
    if (static_cast<int>(from.size()) >= neighbours) break;
    if (!observed[j]) continue;
    from.push_back(query_points[j]);
    to.push_back(current[j]);
  }
  if (from.size() < kMinNeighbours) return false;
  const RobustFit fit = FitRigidRobust(from, to, FitRigid(from, to), floor_m, min_spread_m);
  *moved = fit.pose * query_point;
  double squares = 0;
  for (size_t k = 0; k < fit.inlier_from.size(); ++k) {
    squares += (fit.pose * fit.inlier_from[k] - fit.inlier_to[k]).squaredNorm();
  }
  *residual_m = fit.inlier_from.empty() ? 0 : std::sqrt(squares / fit.inlier_from.size());
  return true;
}

}  // namespace p4d::tracker
