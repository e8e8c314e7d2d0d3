// Pinhole camera intrinsics with OpenCV's radial-tangential distortion, and the pixel <-> ray mapping.
//
// Conventions (see docs/formats.md):
//  - Camera axes are OpenCV's: x right, y down, z forward (the optical axis).
//  - Pixel coordinates are OpenCV's: the centre of the top-left pixel is (0, 0); pixel (u, v) covers
//    [u - 0.5, u + 0.5) x [v - 0.5, v + 0.5). u is the column, v the row.
//  - A "ray" here is the direction of a pixel scaled to unit z: the camera-frame point at z-depth d seen at that
//    pixel is d * (ray.x, ray.y, 1). Depth sensors report z-depth, not range, so no normalisation is needed.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace p4d {

enum class DistortionModel {
  kNone,     // no distortion; coefficients are ignored (and written as zeros)
  kOpenCv,   // OpenCV's k1 k2 p1 p2 k3 ("plumb_bob" in ROS camera_info)
};

// "none" / "opencv"; ParseDistortionModel also accepts ROS's "plumb_bob" and returns false for anything else.
const char* DistortionModelName(DistortionModel model);
bool ParseDistortionModel(const std::string& name, DistortionModel* model);

// Limits of CameraIntrinsics::Check: image sides (larger would overflow image buffers) and the smallest focal length
// (a focal length below a pixel is no camera).
constexpr int kMaxImageSidePx = 32768;
constexpr double kMinFocalPx = 1.0;

struct CameraIntrinsics {
  int width = 0;    // image width, pixels, > 0
  int height = 0;   // image height, pixels, > 0
  double fx = 0;    // focal length along x, pixels, > 0
  double fy = 0;    // focal length along y, pixels, > 0
  double cx = 0;    // principal point x, pixels (OpenCV pixel-centre convention)
  double cy = 0;    // principal point y, pixels
  DistortionModel distortion_model = DistortionModel::kNone;
  std::array<double, 5> distortion = {0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3 (OpenCV order), unitless

  // Throws InputError("<where>: <field>: expected ..., found ...") for a non-positive size or focal length, a
  // non-finite value, or a principal point outside the image.
  void Check(const std::string& where) const;

  // Applies distortion to a normalised image point (x/z, y/z) and returns the distorted normalised point.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;

  // Projects a camera-frame point to pixel coordinates (with distortion). The point must have z > 0; the
  // result is undefined otherwise (callers check depth first).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;

  // The unit-z ray of a pixel, inverting the distortion iteratively. Returns false when the iteration does not
  // reproject to within 1e-6 px (far outside the valid field of view of a strongly distorted lens).
  bool PixelToRay(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray_z1) const;
};

// Unit-z rays of every pixel of a camera, computed once and reused for every frame (undistortion is by far the
// most expensive part of lifting when done per frame). Row-major: pixel (u, v) is at index v * width + u.
struct RayTable {
  int width = 0;
  int height = 0;
  // Interleaved (x, y) of the unit-z ray per pixel; NaN where PixelToRay failed, so such pixels never lift.
  std::vector<float> xy;

  static RayTable Compute(const CameraIntrinsics& intrinsics);
  float x(int u, int v) const { return xy[2 * (static_cast<size_t>(v) * width + u)]; }
  float y(int u, int v) const { return xy[2 * (static_cast<size_t>(v) * width + u) + 1]; }
};

}  // namespace p4d
