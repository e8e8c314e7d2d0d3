// Internal to segmentation (geometry/segment/segment.h): pixels lifted to world points, depth edges, the voxel
// clouds that the static scene and each frame's foreground are thinned into, and what one frame of all cameras
// carries through the steps (SegmentFrame).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "geometry/camera.h"
#include "geometry/episode.h"
#include "geometry/image.h"
#include "geometry/segment/segment.h"

namespace p4d::segment {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

constexpr double kEdgeJumpRel = 0.03;  // a pixel is on a depth edge when its 3 x 3 depth range exceeds this x depth

// What every frame is segmented with: the episode, the options and each camera's ray table.
struct SegmentInputs {
  const Episode& episode;
  const SegmentOptions& options;
  const std::vector<RayTable>& rays;  // per camera
};

// One frame of all cameras as the steps see it: per camera its depth, its foreground (1 = foreground) and the
// masks being labelled (0 = background).
struct SegmentFrame {
  int f = 0;  // frame index
  std::vector<DepthImage> depths;
  std::vector<cv::Mat> foreground;  // CV_8UC1
  std::vector<LabelImage> masks;
};

// Whether pixel (u, v) of a depth image (width x height, row-major) is on a depth edge: the range of the valid
// depths of its 3 x 3 neighbourhood exceeds kEdgeJumpRel x its own depth.
inline bool OnDepthEdge(const std::vector<uint16_t>& depth, int width, int height, int u, int v) {
  const uint16_t centre = depth[static_cast<size_t>(v) * width + u];
  int lo = centre, hi = centre;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= width || vv >= height) continue;
      const int d = depth[static_cast<size_t>(vv) * width + uu];
      if (d == 0) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  return hi - lo > kEdgeJumpRel * centre;
}

// The world point of pixel (u, v) at depth z; false where the lens model has no ray.
inline bool PixelPoint(const RayTable& rays, const Eigen::Isometry3d& world_from_camera, int u, int v, double z,
                       Eigen::Vector3d* point_in_world) {
  const float x = rays.x(u, v), y = rays.y(u, v);
  if (!std::isfinite(x)) return false;
  *point_in_world = world_from_camera * Eigen::Vector3d(x * z, y * z, z);
  return true;
}

// Calls fn(u, v, i, point_in_world) for every `stride`-th pixel of every `stride`-th row (i = v * width + u) whose
// depth depth_m(i) lies in [min_depth_m, max_depth_m] and that has a ray.
template <typename DepthAt, typename Fn>
void ForEachPixelPoint(const RayTable& rays, const Eigen::Isometry3d& world_from_camera, int stride,
                       const SegmentOptions& options, DepthAt depth_m, Fn fn) {
  for (int v = 0; v < rays.height; v += stride) {
    for (int u = 0; u < rays.width; u += stride) {
      const size_t i = static_cast<size_t>(v) * rays.width + u;
      const double z = depth_m(i);
      Eigen::Vector3d p;
      if (z < options.min_depth_m || z > options.max_depth_m || !PixelPoint(rays, world_from_camera, u, v, z, &p)) {
        continue;
      }
      fn(u, v, i, p);
    }
  }
}

// A point of one frame's fused foreground cloud: which pixel it came from.
struct PixelRef {
  int camera = 0;
  int index = 0;  // v * width + u
};

// Cloud voxel grid that remembers which voxel each pixel fell into.
struct VoxelCloud {
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  std::unordered_map<uint64_t, int> index_of;
  std::vector<int> voxel_of_pixel;  // parallel to the pixel list

  // Adds p to the voxel of edge voxel_m it falls in; returns that voxel's index.
  int Add(const Eigen::Vector3d& p, double voxel_m);
  // Each voxel's mean point, in voxel index order.
  Cloud::Ptr Centroids() const;
};

// The mean of a cloud's points (zero for an empty cloud).
Eigen::Vector3f Centroid(const Cloud& cloud);

}  // namespace p4d::segment
