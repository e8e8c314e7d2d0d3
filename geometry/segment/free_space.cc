#include "geometry/segment/free_space.h"

#include <unordered_map>

#include "geometry/segment/scene_points.h"

namespace p4d::segment {

void StaticMap::Finish() {
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    // Leaves may be pruned into larger cubes: cover every finest voxel of the leaf.
    const int span = 1 << (tree->getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey base = it.getIndexKey();
    for (int dx = 0; dx < span; ++dx) {
      for (int dy = 0; dy < span; ++dy) {
        for (int dz = 0; dz < span; ++dz) {
          occupied.insert(Pack(octomap::OcTreeKey(static_cast<uint16_t>(base[0] + dx),
                                                  static_cast<uint16_t>(base[1] + dy),
                                                  static_cast<uint16_t>(base[2] + dz))));
        }
      }
    }
  }
  Dilate();
}

void StaticMap::Dilate() {
  near_occupied.clear();
  for (uint64_t packed : occupied) {
    if (freed.count(packed)) continue;
    const octomap::OcTreeKey k = Unpack(packed);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          near_occupied.insert(Pack(octomap::OcTreeKey(static_cast<uint16_t>(k[0] + dx),
                                                       static_cast<uint16_t>(k[1] + dy),
                                                       static_cast<uint16_t>(k[2] + dz))));
        }
      }
    }
  }
}

bool StaticMap::SeenFree(const Eigen::Vector3d& p) const {
  octomap::OcTreeKey key;
  if (!tree->coordToKeyChecked(p.x(), p.y(), p.z(), key)) return false;
  const uint64_t packed = Pack(key);
  if (near_occupied.count(packed)) return false;
  if (freed.count(packed)) return true;
  const octomap::OcTreeNode* node = tree->search(key);
  return node != nullptr && !tree->isNodeOccupied(node);
}

void InsertDepth(const std::vector<double>& depth_m, const RayTable& rays, const Eigen::Isometry3d& world_from_camera,
                 const SegmentOptions& options, octomap::OcTree* tree) {
  octomap::Pointcloud cloud;
  // Every second pixel: the rays of neighbouring pixels cross the same voxels at these resolutions.
  ForEachPixelPoint(rays, world_from_camera, 2, options, [&](size_t i) { return depth_m[i]; },
                    [&](int, int, size_t, const Eigen::Vector3d& p) {
                      cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
                    });
  const Eigen::Vector3d o = world_from_camera.translation();
  tree->insertPointCloud(cloud, octomap::point3d(o.x(), o.y(), o.z()), -1, false, true);
}

void FindFreedSpace(const Episode& episode, const std::vector<RayTable>& rays, const std::vector<bool>& use_octomap,
                    const SegmentOptions& options, StaticMap* map, Progress* progress) {
  std::unordered_map<uint64_t, int> seen_through;
  const double stop_m = 2 * options.octomap_resolution_m;
  octomap::KeyRay keys;
  for (int f = 0; f < episode.num_frames(); ++f) {
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (!use_octomap[c]) continue;
      const RigCamera& camera = episode.rig.cameras[c];
      const DepthImage depth = LoadFrameDepth(episode, c, f);
      const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[f]);
      const Eigen::Vector3d origin = world_from_camera.translation();
      ForEachPixelPoint(
          rays[c], world_from_camera, 4, options, [&](size_t i) { return depth.data[i] * camera.depth_scale_m; },
          [&](int, int, size_t, const Eigen::Vector3d& p) {
            const Eigen::Vector3d end = p - stop_m * (p - origin).normalized();
            if (!map->tree->computeRayKeys(octomap::point3d(origin.x(), origin.y(), origin.z()),
                                           octomap::point3d(end.x(), end.y(), end.z()), keys)) {
              return;
            }
            for (const octomap::OcTreeKey& key : keys) {
              const uint64_t packed = StaticMap::Pack(key);
              if (map->occupied.count(packed)) ++seen_through[packed];
            }
          });
    }
    ProgressAdvance(progress);
  }
  for (const auto& [packed, count] : seen_through) {
    if (count >= 2) map->freed.insert(packed);
  }
  map->Dilate();
}

}  // namespace p4d::segment
