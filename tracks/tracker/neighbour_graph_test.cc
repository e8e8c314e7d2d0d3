#include "tracks/tracker/neighbour_graph.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "core/random.h"

namespace p4d {
namespace {

TEST(DelaunayNeighbours, SurroundThePointWhereNearestPointsLieOnOneSide) {
  // A dense slab of points on one side (x < 0) and a sparse shell around the origin: the nearest 8 of the origin
  // are all in the slab, its Delaunay neighbours are on every side.
  std::vector<Eigen::Vector3d> points = {Eigen::Vector3d::Zero()};
  Random random{3};
  for (int i = 0; i < 200; ++i) {
    points.emplace_back(-0.012 - 0.01 * random.Uniform(), 0.02 * (random.Uniform() - 0.5),
                        0.02 * (random.Uniform() - 0.5));
  }
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, -1, 0),
                                   Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)}) {
    points.push_back(0.03 * d);
  }
  const std::vector<int> group(points.size(), 0);
  const auto neighbours = DelaunayNeighbours(points, group, 8, 0.1);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  bool has_positive_x = false;
  for (int j : neighbours[0]) {
    EXPECT_NE(j, 0);
    mean += points[j] / neighbours[0].size();
    has_positive_x = has_positive_x || points[j].x() > 0;
  }
  EXPECT_TRUE(has_positive_x);
  EXPECT_GE(neighbours[0].size(), 8u);
  // Nearest first.
  for (size_t k = 1; k < neighbours[0].size(); ++k) {
    EXPECT_LE(points[neighbours[0][k - 1]].norm(), points[neighbours[0][k]].norm() + 1e-12);
  }
}

TEST(DelaunayNeighbours, KeepsGroupsApartAndDropsLongEdges) {
  std::vector<Eigen::Vector3d> points;
  std::vector<int> group;
  Random random{5};
  for (int i = 0; i < 60; ++i) {
    points.emplace_back(0.05 * random.Uniform(), 0.05 * random.Uniform(), 0.05 * random.Uniform());
    group.push_back(i % 2);
  }
  // A far point of group 0: no Delaunay edge reaches it within 1 m, so it gets its nearest points by distance.
  points.emplace_back(5, 5, 5);
  group.push_back(0);
  const auto neighbours = DelaunayNeighbours(points, group, 4, 1.0);
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_GE(neighbours[i].size(), 4u);
    for (int j : neighbours[i]) EXPECT_EQ(group[j], group[i]);
  }
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    for (int j : neighbours[i]) EXPECT_NE(j, 60) << i;  // the far point is nobody's Delaunay neighbour
  }
}

TEST(DelaunayNeighbours, FlatOrSmallGroupsUseTheNearestPoints) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 10; ++i) points.emplace_back(0.01 * i, 0, 0);  // collinear: no 3D triangulation
  const auto neighbours = DelaunayNeighbours(points, std::vector<int>(10, 0), 3, 1.0);
  ASSERT_EQ(neighbours[5].size(), 3u);
  std::vector<int> nearest2(neighbours[5].begin(), neighbours[5].begin() + 2);
  std::sort(nearest2.begin(), nearest2.end());
  EXPECT_EQ(nearest2, (std::vector<int>{4, 6}));
  EXPECT_TRUE(neighbours[5][2] == 3 || neighbours[5][2] == 7) << neighbours[5][2];
}

}  // namespace
}  // namespace p4d
