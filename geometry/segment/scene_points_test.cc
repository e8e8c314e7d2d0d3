#include "geometry/segment/scene_points.h"

#include <gtest/gtest.h>

#include "geometry/segment/test_scene.h"

namespace p4d::segment {
namespace {

TEST(OnDepthEdge, FlatDepthIsNoEdgeAStepIsAndHolesDoNotCount) {
  const int width = 3, height = 3;
  std::vector<uint16_t> depth(width * height, 1000);
  EXPECT_FALSE(OnDepthEdge(depth, width, height, 1, 1));
  depth[0] = 0;  // a hole is no depth
  EXPECT_FALSE(OnDepthEdge(depth, width, height, 1, 1));
  depth[8] = 1031;  // 3.1 % farther than the centre
  EXPECT_TRUE(OnDepthEdge(depth, width, height, 1, 1));
  depth[8] = 1029;
  EXPECT_FALSE(OnDepthEdge(depth, width, height, 1, 1));
  EXPECT_FALSE(OnDepthEdge(depth, width, height, 2, 0));  // a corner has fewer neighbours
  EXPECT_TRUE(OnDepthEdge(depth, width, height, 0, 0));   // a hole beside depth
}

TEST(ForEachPixelPoint, VisitsEveryStrideThPixelWithDepthInRangeAtItsWorldPoint) {
  const CameraIntrinsics k = fixture::SmallIntrinsics();
  const RayTable rays = RayTable::Compute(k);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.translation() = Eigen::Vector3d(0, 0, 0.5);
  SegmentOptions options;
  std::vector<double> depth_m(static_cast<size_t>(k.width) * k.height, 1.0);
  depth_m[0] = 0.05;                     // nearer than min_depth_m
  depth_m[2] = options.max_depth_m + 1;  // farther than max_depth_m
  int visited = 0;
  ForEachPixelPoint(rays, world_from_camera, 2, options, [&](size_t i) { return depth_m[i]; },
                    [&](int u, int v, size_t i, const Eigen::Vector3d& p) {
                      ++visited;
                      EXPECT_EQ(u % 2, 0);
                      EXPECT_EQ(v % 2, 0);
                      EXPECT_EQ(i, static_cast<size_t>(v) * k.width + u);
                      EXPECT_NEAR(p.z(), 1.5, 1e-12);
                      EXPECT_NEAR(p.x(), (u - k.cx) / k.fx, 1e-6);
                    });
  EXPECT_EQ(visited, (k.width / 2) * (k.height / 2) - 2);
}

TEST(VoxelCloud, PointsOfOneVoxelAverageIntoItsCentroid) {
  VoxelCloud grid;
  const double voxel_m = 0.01;
  EXPECT_EQ(grid.Add(Eigen::Vector3d(0.001, 0.002, 0.003), voxel_m), 0);
  EXPECT_EQ(grid.Add(Eigen::Vector3d(-0.005, 0.004, 0.001), voxel_m), 1);  // x < 0: the voxel below
  EXPECT_EQ(grid.Add(Eigen::Vector3d(0.009, 0.008, 0.007), voxel_m), 0);
  const Cloud::Ptr centroids = grid.Centroids();
  ASSERT_EQ(centroids->size(), 2u);
  EXPECT_NEAR((*centroids)[0].x, 0.005, 1e-7);
  EXPECT_NEAR((*centroids)[0].y, 0.005, 1e-7);
  EXPECT_NEAR((*centroids)[0].z, 0.005, 1e-7);
  EXPECT_NEAR((*centroids)[1].x, -0.005, 1e-7);
  const Eigen::Vector3f mean = Centroid(*centroids);
  EXPECT_NEAR(mean.x(), 0.0, 1e-7);
  EXPECT_TRUE(Centroid(Cloud()).isZero());
}

}  // namespace
}  // namespace p4d::segment
