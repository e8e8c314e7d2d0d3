#include "geometry/segment/moving_background.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "geometry/image.h"

namespace p4d {
namespace {

constexpr int kStride = 2;                   // references lifted at every second pixel and row; cells are 2 x 2
constexpr int kNoiseFrames = 2;              // frames whose differences from their background fit the noise
constexpr float kNoDepth = std::numeric_limits<float>::infinity();

}  // namespace

MovingBackground::MovingBackground(const Episode& episode, int camera, const RayTable& rays,
                                   const MovingBackgroundOptions& options)
    : episode_(episode), camera_(camera), options_(options) {
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  const int frames = episode.num_frames();
  const int count = std::min(frames, options.reference_frames);
  std::vector<int> chosen;
  for (int k = 0; k < count; ++k) {
    chosen.push_back(count == 1 ? 0
                                : static_cast<int>(std::lround(static_cast<double>(k) * (frames - 1) / (count - 1))));
  }
  for (int f : chosen) {
    const DepthImage depth = LoadFrameDepth(episode, camera, f);
    const Eigen::Isometry3d world_from_camera = rig_camera.WorldFromCamera(episode.frames[f]);
    std::vector<Eigen::Vector3f> points;
    for (int v = 0; v < depth.height; v += kStride) {
      for (int u = 0; u < depth.width; u += kStride) {
        const double z = depth.at(u, v) * rig_camera.depth_scale_m;
        const float x = rays.x(u, v), y = rays.y(u, v);
        if (z < options.min_depth_m || z > options.max_depth_m || !std::isfinite(x)) continue;
        points.push_back((world_from_camera * Eigen::Vector3d(x * z, y * z, z)).cast<float>());
      }
    }
    references_.push_back(std::move(points));
  }
  // The noise: how frames between the first references differ from their background where it is (nearly) the same
  // surface (not the references themselves, which are part of their own background).
  std::vector<StillChange> changes;
  for (int k = 0; k + 1 < static_cast<int>(chosen.size()) && k < kNoiseFrames; ++k) {
    const int f = (chosen[k] + chosen[k + 1]) / 2;
    if (f == chosen[k]) continue;
    const cv::Mat background = At(f, /*nearest_in_window=*/false);
    const DepthImage depth = LoadFrameDepth(episode, camera, f);
    for (int v = 0; v < depth.height; ++v) {
      for (int u = 0; u < depth.width; ++u) {
        const double z = depth.at(u, v) * rig_camera.depth_scale_m, b = background.at<float>(v / kStride, u / kStride);
        if (z <= 0 || b <= 0 || std::abs(z - b) > kMaxStillChangeRel * b) continue;
        changes.push_back({static_cast<float>(b), static_cast<float>(std::abs(z - b))});
      }
    }
  }
  noise_ = FitDepthNoise(std::move(changes));
}

cv::Mat MovingBackground::At(int f, bool nearest_in_window) const {
  const RigCamera& camera = episode_.rig.cameras[camera_];
  const int width = (camera.intrinsics.width + kStride - 1) / kStride;
  const int height = (camera.intrinsics.height + kStride - 1) / kStride;
  const Eigen::Isometry3f camera_from_world = camera.WorldFromCamera(episode_.frames[f]).inverse().cast<float>();
  // Per reference a z-buffer of the cells; then per cell the quantile over the references that reached it.
  std::vector<cv::Mat> buffers;
  for (const std::vector<Eigen::Vector3f>& points : references_) {
    cv::Mat buffer(height, width, CV_32F, cv::Scalar(kNoDepth));
    for (const Eigen::Vector3f& world : points) {
      const Eigen::Vector3f p = camera_from_world * world;
      if (p.z() <= 0) continue;
      const Eigen::Vector2d pixel = camera.intrinsics.Project(p.cast<double>());
      const int cu = static_cast<int>(std::lround(pixel.x())) / kStride;
      const int cv_ = static_cast<int>(std::lround(pixel.y())) / kStride;
      if (pixel.x() < -0.5 || pixel.y() < -0.5 || cu >= width || cv_ >= height) continue;
      float& cell = buffer.at<float>(cv_, cu);
      cell = std::min(cell, p.z());
    }
    buffers.push_back(std::move(buffer));
  }
  cv::Mat background(height, width, CV_32F, cv::Scalar(0));
  std::vector<float> values;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      values.clear();
      for (const cv::Mat& buffer : buffers) {
        const float z = buffer.at<float>(v, u);
        if (z != kNoDepth) values.push_back(z);
      }
      if (values.empty()) continue;
      const size_t rank = std::min(values.size() - 1,
                                   static_cast<size_t>(std::floor(options_.quantile * (values.size() - 1) + 0.5)));
      std::nth_element(values.begin(), values.begin() + rank, values.end());
      background.at<float>(v, u) = values[rank];
    }
  }
  if (!nearest_in_window) return background;
  // The nearest background within the window: cells without one must not win, so they count as far for the minimum.
  cv::Mat nearest = background.clone();
  nearest.setTo(kNoDepth, background == 0);
  const int radius = std::max(1, options_.window_px / kStride);
  cv::erode(nearest, nearest, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  nearest.setTo(0, nearest == kNoDepth);
  return nearest;
}

}  // namespace p4d
