#include "geometry/segment/free_space.h"

#include <gtest/gtest.h>

#include "geometry/segment/test_scene.h"

namespace p4d::segment {
namespace {

// The static map of one camera at the origin seeing a wall at 1 m.
StaticMap WallMap(const SegmentOptions& options) {
  const CameraIntrinsics k = fixture::SmallIntrinsics();
  StaticMap map;
  map.tree = std::make_unique<octomap::OcTree>(options.octomap_resolution_m);
  const std::vector<double> wall_m(static_cast<size_t>(k.width) * k.height, 1.0);
  InsertDepth(wall_m, RayTable::Compute(k), Eigen::Isometry3d::Identity(), options, map.tree.get());
  map.tree->updateInnerOccupancy();
  map.Finish();
  return map;
}

TEST(StaticMap, SpaceInFrontOfTheWallIsFreeTheWallAndWhatLiesBehindItAreNot) {
  const SegmentOptions options;
  const StaticMap map = WallMap(options);
  EXPECT_FALSE(map.occupied.empty());
  EXPECT_TRUE(map.SeenFree(Eigen::Vector3d(0, 0, 0.5)));
  EXPECT_FALSE(map.SeenFree(Eigen::Vector3d(0, 0, 1.0)));    // occupied
  EXPECT_FALSE(map.SeenFree(Eigen::Vector3d(0, 0, 0.992)));  // next to an occupied voxel
  EXPECT_FALSE(map.SeenFree(Eigen::Vector3d(0, 0, 1.5)));    // unknown
}

TEST(StaticMap, FreedSpaceCountsAsFree) {
  const SegmentOptions options;
  StaticMap map = WallMap(options);
  map.freed = map.occupied;  // the whole wall moved away
  map.Dilate();
  EXPECT_TRUE(map.near_occupied.empty());
  const octomap::point3d wall = map.tree->keyToCoord(StaticMap::Unpack(*map.occupied.begin()));
  EXPECT_TRUE(map.SeenFree(Eigen::Vector3d(wall.x(), wall.y(), wall.z())));
  const octomap::OcTreeKey key(1, 2, 3);
  EXPECT_EQ(StaticMap::Unpack(StaticMap::Pack(key)), key);
}

}  // namespace
}  // namespace p4d::segment
