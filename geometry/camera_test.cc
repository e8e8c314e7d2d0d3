#include "geometry/camera.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

// OpenCV's published calibration of its left*.jpg chessboard samples: strong barrel distortion.
CameraIntrinsics OpenCvSampleCamera() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 532.80992189;
  k.fy = 532.93346422;
  k.cx = 342.4952186;
  k.cy = 233.8879292;
  k.distortion_model = DistortionModel::kOpenCv;
  k.distortion = {-0.281325576, 0.0291130406, 0.0012123433, -0.000140825372, 0.154865844};
  return k;
}

TEST(CameraIntrinsics, PixelRayPixelRoundTripWithDistortionWithin1e6Px) {
  const CameraIntrinsics k = OpenCvSampleCamera();
  double worst = 0;
  for (double v = 0; v <= 479; v += 7.3) {
    for (double u = 0; u <= 639; u += 6.1) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(k.PixelToRay({u, v}, &ray)) << u << " " << v;
      EXPECT_DOUBLE_EQ(ray.z(), 1.0);
      worst = std::max(worst, (k.Project(2.5 * ray) - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(CameraIntrinsics, ProjectsKnownPointWithoutDistortion) {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 500;
  k.fy = 400;
  k.cx = 320;
  k.cy = 240;
  const Eigen::Vector2d pixel = k.Project({0.2, -0.1, 2.0});
  EXPECT_DOUBLE_EQ(pixel.x(), 320 + 500 * 0.1);
  EXPECT_DOUBLE_EQ(pixel.y(), 240 - 400 * 0.05);
}

TEST(CameraIntrinsics, DistortionMatchesOpenCvFormula) {
  const CameraIntrinsics k = OpenCvSampleCamera();
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const auto& d = k.distortion;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const Eigen::Vector2d distorted = k.Distort({x, y});
  EXPECT_NEAR(distorted.x(), x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x), 1e-15);
  EXPECT_NEAR(distorted.y(), y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y, 1e-15);
}

TEST(RayTable, MatchesPixelToRayEverywhere) {
  const CameraIntrinsics k = OpenCvSampleCamera();
  const RayTable table = RayTable::Compute(k);
  ASSERT_EQ(table.xy.size(), 2u * 640 * 480);
  for (int v = 0; v < 480; v += 37) {
    for (int u = 0; u < 640; u += 41) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(k.PixelToRay({u, v}, &ray));
      EXPECT_NEAR(table.x(u, v), ray.x(), 1e-6);
      EXPECT_NEAR(table.y(u, v), ray.y(), 1e-6);
    }
  }
}

TEST(CameraIntrinsics, CheckRejectsNegativeFocalLength) {
  CameraIntrinsics k = OpenCvSampleCamera();
  k.fx = -500;
  try {
    k.Check("rig.yaml: cameras[0]");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "rig.yaml: cameras[0]: fx: expected a focal length of at least 1 pixel, found -500");
  }
}

TEST(CameraIntrinsics, CheckRejectsPrincipalPointOutsideImage) {
  CameraIntrinsics k = OpenCvSampleCamera();
  k.cx = 700;
  EXPECT_INPUT_ERROR(k.Check("x"), "x: cx: expected a principal point inside [-0.5, 639.5] px, found 700");
}

}  // namespace
}  // namespace p4d
