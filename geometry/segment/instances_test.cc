#include "geometry/segment/instances.h"

#include <algorithm>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

namespace p4d::segment {
namespace {

// A 6 x 6 x 6 block of points 5 mm apart from `corner`.
void AddBlock(const Eigen::Vector3f& corner, Cloud* cloud, int side = 6) {
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      for (int k = 0; k < side; ++k) {
        const Eigen::Vector3f p = corner + 0.005f * Eigen::Vector3f(i, j, k);
        cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      }
    }
  }
}

TEST(RigidOverlap, AShiftedCopyOverlapsWhollyAnotherShapeDoesNot) {
  // 300 seeded points in a 3 cm cube (no lattice, whose shifts by a spacing would align too), and a copy 2 mm away.
  std::mt19937 random(5);
  std::uniform_real_distribution<float> in_cube(0, 0.03f);
  Cloud::Ptr first(new Cloud), current(new Cloud), other(new Cloud);
  for (int i = 0; i < 300; ++i) {
    const pcl::PointXYZ p(in_cube(random), in_cube(random), in_cube(random));
    first->push_back(p);
    current->push_back(pcl::PointXYZ(p.x + 0.002f, p.y, p.z));
    other->push_back(pcl::PointXYZ(p.x, p.y, 0.1f * p.z));  // flattened
  }
  Eigen::Matrix4f first_from_current = Eigen::Matrix4f::Identity();
  EXPECT_GT(RigidOverlap(current, first, 0.001, &first_from_current), 0.95);
  EXPECT_NEAR(first_from_current(0, 3), -0.002, 2e-4);
  Eigen::Matrix4f first_from_other = Eigen::Matrix4f::Identity();
  EXPECT_LT(RigidOverlap(other, first, 0.001, &first_from_other), 0.5);
}

TEST(InstanceLabeller, ClustersBecomeInstancesThatKeepTheirIdentityAsTheyMove) {
  SegmentOptions options;
  InstanceLabeller labeller(3);  // values 1, 2 are known bodies
  Cloud::Ptr frame0(new Cloud);
  AddBlock(Eigen::Vector3f(0, 0, 0), frame0.get());
  AddBlock(Eigen::Vector3f(0.2f, 0, 0), frame0.get());
  AddBlock(Eigen::Vector3f(0, 0.2f, 0), frame0.get(), 2);  // 8 points: under min_cluster_points
  int64_t dropped = 0;
  const std::vector<int> label0 = labeller.Label(frame0, options, &dropped);
  EXPECT_EQ(dropped, 8);
  const int first = label0.front(), second = label0[216];  // the clusters' order is PCL's
  EXPECT_EQ(std::min(first, second), 3);
  EXPECT_EQ(std::max(first, second), 4);
  EXPECT_EQ(label0.back(), 0);
  std::map<int, SegmentValue> values;
  labeller.CheckRigidity(0, frame0, label0, options, &values);
  ASSERT_EQ(values.size(), 2u);
  EXPECT_EQ(values[3].label, "object");
  EXPECT_EQ(values[4].first_frame, 0);

  // Frame 1: the blocks swap order in the cloud and move 1 cm; a new block appears.
  Cloud::Ptr frame1(new Cloud);
  AddBlock(Eigen::Vector3f(0.21f, 0, 0), frame1.get());
  AddBlock(Eigen::Vector3f(0.01f, 0, 0), frame1.get());
  AddBlock(Eigen::Vector3f(0, 0, 0.3f), frame1.get());
  const std::vector<int> label1 = labeller.Label(frame1, options, &dropped);
  EXPECT_EQ(label1.front(), second);
  EXPECT_EQ(label1[216], first);
  EXPECT_EQ(label1.back(), 5);
  labeller.CheckRigidity(1, frame1, label1, options, &values);
  labeller.Finish(options, &values);
  EXPECT_EQ(values.size(), 3u);
  EXPECT_TRUE(values[3].rigid);  // never checked (rigid_check_stride 5): overlap 1
  EXPECT_EQ(values[3].rigid_overlap, 1);
}

TEST(NearestPoints, TheSameNeighboursAsPclsSearchPerQuery) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> coordinate(-0.2f, 0.2f);
  Cloud::Ptr points(new Cloud);
  Cloud queries;
  for (int i = 0; i < 3000; ++i) points->push_back(pcl::PointXYZ(coordinate(random), coordinate(random), coordinate(random)));
  for (int i = 0; i < 100; ++i) points->push_back((*points)[i]);  // exact duplicates: ties
  for (int i = 0; i < 800; ++i) queries.push_back(pcl::PointXYZ(coordinate(random), coordinate(random), coordinate(random)));
  for (int i = 0; i < 50; ++i) queries.push_back((*points)[i]);  // on a duplicated point
  const Nearest nearest = NearestPoints(*points, queries);
  ASSERT_EQ(nearest.index.size(), queries.size());
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(points);
  std::vector<int> index(1);
  std::vector<float> squared(1);
  for (size_t q = 0; q < queries.size(); ++q) {
    ASSERT_EQ(tree.nearestKSearch(queries[q], 1, index, squared), 1);
    EXPECT_EQ(nearest.index[q], index[0]) << q;
    EXPECT_EQ(nearest.squared[q], squared[0]) << q;
  }
  EXPECT_EQ(nearest.squared[800], 0.0f);
  EXPECT_TRUE(NearestPoints(*points, Cloud{}).index.empty());
}

// PCL's own clusters of `cloud` (its kd-tree search), every size kept: the reference.
std::vector<pcl::PointIndices> PclClusters(const Cloud::Ptr& cloud, double tolerance_m) {
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
  extraction.setClusterTolerance(tolerance_m);
  extraction.setMinClusterSize(1);
  extraction.setMaxClusterSize(std::numeric_limits<int>::max());
  extraction.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  extraction.setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  extraction.extract(clusters);
  return clusters;
}

TEST(EuclideanClusters, TheSameClustersAsPclsKdTreeSearch) {
  std::mt19937 random(11);
  std::uniform_real_distribution<float> coordinate(0, 0.3f);
  Cloud::Ptr cloud(new Cloud);
  // Blocks 5 mm apart inside, scattered points between them: clusters of many sizes, ties in size among the blocks.
  for (int b = 0; b < 6; ++b) AddBlock(Eigen::Vector3f(0.1f * b, 0, 0), cloud.get(), 2 + b % 3);
  for (int i = 0; i < 1500; ++i) cloud->push_back(pcl::PointXYZ(coordinate(random), coordinate(random), coordinate(random)));
  const std::vector<pcl::PointIndices> grid = EuclideanClusters(cloud, 0.015);
  const std::vector<pcl::PointIndices> reference = PclClusters(cloud, 0.015);
  ASSERT_GT(reference.size(), 20u);
  ASSERT_EQ(grid.size(), reference.size());
  for (size_t k = 0; k < grid.size(); ++k) EXPECT_EQ(grid[k].indices, reference[k].indices) << k;
  EXPECT_TRUE(EuclideanClusters(Cloud::Ptr(new Cloud), 0.015).empty());
}

// Denser clouds across the origin (cells on both sides of 0), at tolerances from below to above the spacing of
// the blocks' lattice (points exactly one tolerance apart).
TEST(EuclideanClusters, TheSameClustersAsPclsAtManyTolerances) {
  std::mt19937 random(13);
  std::uniform_real_distribution<float> coordinate(-0.2f, 0.2f);
  Cloud::Ptr cloud(new Cloud);
  for (int b = 0; b < 4; ++b) AddBlock(Eigen::Vector3f(-0.1f + 0.06f * b, -0.01f, -0.005f), cloud.get(), 4 + b);
  for (int i = 0; i < 5000; ++i) cloud->push_back(pcl::PointXYZ(coordinate(random), coordinate(random), coordinate(random)));
  for (double tolerance : {0.004, 0.005, 0.01, 0.015, 0.03}) {
    const std::vector<pcl::PointIndices> reference = PclClusters(cloud, tolerance);
    const std::vector<pcl::PointIndices> grid = EuclideanClusters(cloud, tolerance);
    ASSERT_EQ(grid.size(), reference.size()) << tolerance;
    for (size_t k = 0; k < grid.size(); ++k) ASSERT_EQ(grid[k].indices, reference[k].indices) << tolerance << " " << k;
  }
}

}  // namespace
}  // namespace p4d::segment
