#include "tracks/tracker/visibility.h"

#include <gtest/gtest.h>

#include "tracks/tracker/test_views.h"

namespace p4d::tracker {
namespace {

using testing::MakeView;
using testing::TestIntrinsics;

constexpr double kEdgeJumpRel = 0.03;

// A fronto-parallel wall at 1 m, seen by one camera at the origin; margins 3 mm + 0.3 %, no noise.
class WallTest : public ::testing::Test {
 protected:
  WallTest()
      : k_(TestIntrinsics()),
        view_(MakeView(k_, [](double, double) { return 1.0; }, 5)),
        rays_(RayTable::Compute(k_)),
        camera_{&view_, &k_, &rays_} {}
  int Visible(const Vec3& p, const Vec3& normal = Vec3::Zero(), int segment = -1) const {
    return VisibleIn(camera_, p, normal, segment, margin_, kEdgeJumpRel);
  }
  CameraIntrinsics k_;
  View view_;
  RayTable rays_;
  RegistrationView camera_;
  DepthMargin margin_{0.003, 0.003, {}};
};

TEST_F(WallTest, APointOnTheSurfaceIsVisibleAndOneBehindOrInFrontIsNot) {
  EXPECT_EQ(Visible({0.05, -0.02, 1.0}), 1);
  EXPECT_EQ(Visible({0.05, -0.02, 1.005}), 1);  // within 3 mm + 0.3 % = 6 mm
  EXPECT_EQ(Visible({0.05, -0.02, 1.05}), 0);   // hidden behind the wall
  EXPECT_EQ(Visible({0.05, -0.02, 0.95}), 0);   // floating in front of the observed surface
  EXPECT_EQ(Visible({0.0, 0.0, -1.0}), 0);      // behind the camera
  EXPECT_EQ(Visible({5.0, 0.0, 1.0}), 0);       // outside the image
}

TEST_F(WallTest, NormalsAndSegmentsDecideToo) {
  EXPECT_EQ(Visible({0, 0, 1}, Vec3(0, 0, -1)), 1);  // faces the camera
  EXPECT_EQ(Visible({0, 0, 1}, Vec3(0, 0, 1)), 0);   // faces away
  EXPECT_EQ(Visible({0, 0, 1}, Vec3::Zero(), 5), 1);  // on its own mask value
  EXPECT_EQ(Visible({0, 0, 1}, Vec3::Zero(), 7), 0);  // on another
}

TEST_F(WallTest, ASensorHoleIsUnknownOnlyOnTheOwnSegment) {
  // A 5 x 5 hole around the centre pixel.
  for (int v = 21; v <= 25; ++v) {
    for (int u = 29; u <= 33; ++u) view_.depth.data[static_cast<size_t>(v) * k_.width + u] = 0;
  }
  const Vec3 centre(0.005, 0.005, 1.0);  // pixel (32, 24)
  EXPECT_EQ(Visible(centre, Vec3::Zero(), 5), -1);
  EXPECT_EQ(Visible(centre, Vec3::Zero(), 7), 0);
  // Next to the hole the 3 x 3 neighbourhood still has depth.
  EXPECT_EQ(Visible({0.005 + 0.02, 0.005, 1.0}), 1);  // pixel (34, 24): its own depth is there
}

TEST(Visibility, TheTangentPlaneJudgesSlantedSurfacesFairly) {
  // A wall slanted at 60 degrees: z = 1 + 1.7 x. A point 0.45 px off its pixel's centre lies 7.6 mm off the depth
  // there, outside the 6 mm margin along the ray but on the tangent plane that its normal gives.
  const CameraIntrinsics k = TestIntrinsics();
  const double slope = 1.7;
  const View view = MakeView(k, [&](double x, double) { return 1 / (1 - slope * x); });
  const RayTable rays = RayTable::Compute(k);
  const RegistrationView camera{&view, &k, &rays};
  const DepthMargin margin{0.003, 0.003, 0};
  const double x = (0.45 + 32 - k.cx) / k.fx;  // ray through u = 32.45, v = cy
  const double z = 1 / (1 - slope * x);
  const Vec3 point(x * z, 0, z);
  const Vec3 normal = Vec3(slope, 0, -1).normalized();  // towards the camera
  EXPECT_EQ(VisibleIn(camera, point, Vec3::Zero(), -1, margin, kEdgeJumpRel), 0);
  EXPECT_EQ(VisibleIn(camera, point, normal, -1, margin, kEdgeJumpRel), 1);
}

TEST(Visibility, MarginsWidenWithDepthAndNoise) {
  const DepthMargin margin{0.003, 0.003, {0, 0.002}};
  EXPECT_DOUBLE_EQ(margin.Noise(2.0), 0.008);
  EXPECT_DOUBLE_EQ(margin.At(2.0), 0.003 + 0.006 + 3 * 0.008);
  const DepthMargin with_floor{0.003, 0.003, {0.006, 0.002}};
  EXPECT_DOUBLE_EQ(with_floor.Noise(2.0), 0.01);  // sqrt(6^2 + 8^2) mm
}

TEST(Visibility, QueryNormalsComeFromTheDepth) {
  const CameraIntrinsics k = TestIntrinsics();
  const View view = MakeView(k, [](double, double) { return 0.5; });  // a wall at 0.5 m: 5 mm per pixel
  const RayTable rays = RayTable::Compute(k);
  const std::vector<RegistrationView> cameras = {{&view, &k, &rays}};
  const Vec3 clean = QueryNormal(cameras, {0.025, 0.01, 0.5}, {0.003, 0.003, 0}, kEdgeJumpRel);
  EXPECT_NEAR(clean.z(), -1, 1e-9);
  const Vec3 noisy = QueryNormal(cameras, {0.025, 0.01, 0.5}, {0.003, 0.003, 0.002}, kEdgeJumpRel);
  EXPECT_NEAR(noisy.z(), -1, 1e-6);  // a plane fit over 5 x 5 pixels
  EXPECT_EQ(QueryNormal(cameras, {0.025, 0.01, 0.6}, {0.003, 0.003, 0}, kEdgeJumpRel), Vec3::Zero());  // off the depth
}

TEST(Visibility, DepthNearFindsTheExpectedSideOfAnEdge) {
  const CameraIntrinsics k = TestIntrinsics();
  const View step = MakeView(k, [](double x, double) { return x < 0.005 ? 1.0 : 1.5; });  // edge at u = 32
  bool edge = false;
  EXPECT_NEAR(DepthNear(step, 32, 10, 1.0, kEdgeJumpRel, &edge), 1.0, 1e-4);
  EXPECT_TRUE(edge);
  EXPECT_NEAR(DepthNear(step, 32, 10, 1.6, kEdgeJumpRel, &edge), 1.5, 1e-4);
  DepthNear(step, 10, 10, 0, kEdgeJumpRel, &edge);
  EXPECT_FALSE(edge);
}

}  // namespace
}  // namespace p4d::tracker
