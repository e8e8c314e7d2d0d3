#include "geometry/segment/table_plane.h"

#include <gtest/gtest.h>

namespace p4d::segment {
namespace {

// A 20 x 20 grid on the plane z = 0 (1 cm apart) and a small box of points above it.
Cloud::Ptr TableWithBox(int grid = 20) {
  Cloud::Ptr cloud(new Cloud);
  for (int i = 0; i < grid; ++i) {
    for (int j = 0; j < grid; ++j) cloud->push_back(pcl::PointXYZ(0.01f * i, 0.01f * j, 0));
  }
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) cloud->push_back(pcl::PointXYZ(0.05f + 0.01f * i, 0.05f, 0.02f + 0.01f * j));
  }
  return cloud;
}

TEST(FitTablePlane, FindsTheDominantPlaneWithItsNormalTowardsTheCameras) {
  const SegmentOptions options;
  const TablePlane above = FitTablePlane(TableWithBox(), options, Eigen::Vector3d(0.1, 0.1, 1));
  ASSERT_TRUE(above.found);
  EXPECT_NEAR(above.plane[2], 1, 1e-6);
  EXPECT_NEAR(above.plane[3], 0, 1e-6);
  EXPECT_TRUE(above.Holds(Eigen::Vector3d(0.3, 0.3, 0.005), options.plane_distance_m));
  EXPECT_TRUE(above.Holds(Eigen::Vector3d(0.3, 0.3, -0.5), options.plane_distance_m));  // below the table
  EXPECT_FALSE(above.Holds(Eigen::Vector3d(0.3, 0.3, 0.02), options.plane_distance_m));
  const TablePlane below = FitTablePlane(TableWithBox(), options, Eigen::Vector3d(0.1, 0.1, -1));
  ASSERT_TRUE(below.found);
  EXPECT_NEAR(below.plane[2], -1, 1e-6);
}

TEST(FitTablePlane, NeedsAHundredPointsAndTheMinimumShare) {
  SegmentOptions options;
  EXPECT_FALSE(FitTablePlane(TableWithBox(8), options, Eigen::Vector3d(0, 0, 1)).found);  // 64 + 25 points
  options.min_plane_fraction = 0.95;  // the plane holds 400 of 425
  const TablePlane none = FitTablePlane(TableWithBox(), options, Eigen::Vector3d(0, 0, 1));
  EXPECT_FALSE(none.found);
  EXPECT_FALSE(none.Holds(Eigen::Vector3d::Zero(), options.plane_distance_m));
}

}  // namespace
}  // namespace p4d::segment
