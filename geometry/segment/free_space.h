// Internal to segmentation (geometry/segment/segment.h): free space for `--foreground octomap`. An OctoMap
// occupancy map of the static scene is built from depth (InsertDepth); a pixel whose world point lies in space that
// map saw free, not near an occupied voxel, is foreground. Occupied space that later frames see through is freed
// (FindFreedSpace: what stood there moved away) and counts as free too.
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <octomap/OcTree.h>

#include "core/progress.h"
#include "geometry/camera.h"
#include "geometry/episode.h"
#include "geometry/segment/segment.h"

namespace p4d::segment {

// The static scene's occupancy: occupied voxels (dilated by one voxel, so that a surface point quantised into the
// free voxel next to it still counts as static) and the octree for free / unknown.
struct StaticMap {
  std::unique_ptr<octomap::OcTree> tree;
  std::unordered_set<uint64_t> occupied;       // finest voxels of occupied leaves
  std::unordered_set<uint64_t> freed;          // occupied voxels that later frames see through
  std::unordered_set<uint64_t> near_occupied;  // occupied and not freed, dilated by one voxel

  static uint64_t Pack(const octomap::OcTreeKey& k) {
    return (static_cast<uint64_t>(k[0]) << 32) | (static_cast<uint64_t>(k[1]) << 16) | k[2];
  }
  static octomap::OcTreeKey Unpack(uint64_t packed) {
    return octomap::OcTreeKey(static_cast<uint16_t>(packed >> 32), static_cast<uint16_t>(packed >> 16),
                              static_cast<uint16_t>(packed));
  }
  // After the tree's last insertion (and updateInnerOccupancy): `occupied` from its occupied leaves, then Dilate.
  void Finish();
  // `near_occupied` from `occupied` less `freed`.
  void Dilate();
  // Foreground: in space the static map saw free, or that was occupied and became free (a body that moved away);
  // not near a still-occupied voxel, not unknown.
  bool SeenFree(const Eigen::Vector3d& p) const;
};

// Inserts the rays of every second pixel and row of a depth image (metres per pixel, v * width + u; depths outside
// [min_depth_m, max_depth_m] skipped) seen from world_from_camera into `tree`.
void InsertDepth(const std::vector<double>& depth_m, const RayTable& rays, const Eigen::Isometry3d& world_from_camera,
                 const SegmentOptions& options, octomap::OcTree* tree);

// Space the static map holds occupied but that frames of the octomap cameras see through (their rays pass it more
// than two voxels before the surface they hit, in two frames at least): what stood there at the start has moved.
// Every fourth pixel of every row and column.
void FindFreedSpace(const Episode& episode, const std::vector<RayTable>& rays, const std::vector<bool>& use_octomap,
                    const SegmentOptions& options, StaticMap* map, Progress* progress);

}  // namespace p4d::segment
