#include "geometry/camera.h"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/error.h"

namespace p4d {
namespace {

std::string Num(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

cv::Matx33d CameraMatrix(const CameraIntrinsics& k) { return {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1}; }

// OpenCV's iterative undistortion, run to convergence in pixels (its default stops after 5 iterations, which
// leaves errors of 1e-2 px near the corners of a strongly distorted image).
void UndistortToRays(const CameraIntrinsics& k, const std::vector<cv::Point2d>& pixels,
                     std::vector<cv::Point2d>* normalized) {
  if (k.distortion_model == DistortionModel::kNone) {
    normalized->resize(pixels.size());
    for (size_t i = 0; i < pixels.size(); ++i) {
      (*normalized)[i] = {(pixels[i].x - k.cx) / k.fx, (pixels[i].y - k.cy) / k.fy};
    }
    return;
  }
  cv::Mat distortion(1, 5, CV_64F, const_cast<double*>(k.distortion.data()));
  cv::undistortPoints(pixels, *normalized, CameraMatrix(k), distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-10));
}

}  // namespace

const char* DistortionModelName(DistortionModel model) {
  return model == DistortionModel::kNone ? "none" : "opencv";
}

bool ParseDistortionModel(const std::string& name, DistortionModel* model) {
  if (name == "none") {
    *model = DistortionModel::kNone;
  } else if (name == "opencv" || name == "plumb_bob" || name == "radtan") {
    *model = DistortionModel::kOpenCv;
  } else {
    return false;
  }
  return true;
}

void CameraIntrinsics::Check(const std::string& where) const {
  const std::string sides = "a number of pixels in [1, " + std::to_string(kMaxImageSidePx) + "]";
  if (width <= 0 || width > kMaxImageSidePx) throw InputError(where, "width", sides, Num(width));
  if (height <= 0 || height > kMaxImageSidePx) throw InputError(where, "height", sides, Num(height));
  const std::string focal = "a focal length of at least " + Num(kMinFocalPx) + " pixel";
  if (!(fx >= kMinFocalPx) || !std::isfinite(fx)) throw InputError(where, "fx", focal, Num(fx));
  if (!(fy >= kMinFocalPx) || !std::isfinite(fy)) throw InputError(where, "fy", focal, Num(fy));
  if (!(cx >= -0.5 && cx <= width - 0.5)) {
    throw InputError(where, "cx", "a principal point inside [-0.5, " + Num(width - 0.5) + "] px", Num(cx));
  }
  if (!(cy >= -0.5 && cy <= height - 0.5)) {
    throw InputError(where, "cy", "a principal point inside [-0.5, " + Num(height - 0.5) + "] px", Num(cy));
  }
  for (size_t i = 0; i < distortion.size(); ++i) {
    if (!std::isfinite(distortion[i])) {
      throw InputError(where, "distortion[" + std::to_string(i) + "]", "a finite number", Num(distortion[i]));
    }
  }
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& normalized) const {
  if (distortion_model == DistortionModel::kNone) return normalized;
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double x = normalized.x(), y = normalized.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d CameraIntrinsics::Project(const Eigen::Vector3d& point_in_camera) const {
  const Eigen::Vector2d distorted = Distort(point_in_camera.head<2>() / point_in_camera.z());
  return {fx * distorted.x() + cx, fy * distorted.y() + cy};
}

bool CameraIntrinsics::PixelToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_z1) const {
  std::vector<cv::Point2d> normalized;
  UndistortToRays(*this, {cv::Point2d(pixel.x(), pixel.y())}, &normalized);
  *ray_z1 = Eigen::Vector3d(normalized[0].x, normalized[0].y, 1.0);
  return (Project(*ray_z1) - pixel).norm() <= 1e-6;
}

RayTable RayTable::Compute(const CameraIntrinsics& intrinsics) {
  RayTable table;
  table.width = intrinsics.width;
  table.height = intrinsics.height;
  const size_t count = static_cast<size_t>(table.width) * table.height;
  std::vector<cv::Point2d> pixels;
  pixels.reserve(count);
  for (int v = 0; v < table.height; ++v) {
    for (int u = 0; u < table.width; ++u) pixels.emplace_back(u, v);
  }
  std::vector<cv::Point2d> normalized;
  UndistortToRays(intrinsics, pixels, &normalized);
  table.xy.resize(2 * count);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d ray(normalized[i].x, normalized[i].y, 1.0);
    const bool ok = (intrinsics.Project(ray) - Eigen::Vector2d(pixels[i].x, pixels[i].y)).norm() <= 1e-6;
    table.xy[2 * i] = ok ? static_cast<float>(ray.x()) : nan;
    table.xy[2 * i + 1] = ok ? static_cast<float>(ray.y()) : nan;
  }
  return table;
}

}  // namespace p4d
