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
  const cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(kFlowPreset);
  dis->calc(current, upcoming, flow.forward);
  dis->calc(upcoming, current, flow.backward);
  cv::cornerMinEigenVal(current, flow.texture, kTextureWindowPx, kTextureSobelAperture);
  return flow;
}

bool FollowPixel(const FollowFlow& flow, const cv::Point2f& from, double min_texture, double max_fb_error_px,
                 cv::Point2f* to) {
  if (!Inside(flow.forward, from)) return false;
  const int u = static_cast<int>(std::lround(from.x)), v = static_cast<int>(std::lround(from.y));
  if (flow.texture.at<float>(v, u) < min_texture) return false;
  const cv::Point2f landed = from + SampleFlow(flow.forward, from);
  if (!Inside(flow.backward, landed)) return false;
  const cv::Point2f returned = landed + SampleFlow(flow.backward, landed);
  if (std::hypot(returned.x - from.x, returned.y - from.y) > max_fb_error_px) return false;
  *to = landed;
  return true;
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
