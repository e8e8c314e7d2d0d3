#include "geometry/segment/scene_points.h"

#include <cmath>

namespace p4d::segment {

int VoxelCloud::Add(const Eigen::Vector3d& p, double voxel_m) {
  const auto key = [&](double x) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / voxel_m)) + (1 << 20)) & 0x1fffff;
  };
  const uint64_t k = (key(p.x()) << 42) | (key(p.y()) << 21) | key(p.z());
  auto [it, inserted] = index_of.try_emplace(k, static_cast<int>(sum.size()));  // no node made for a known voxel
  if (inserted) {
    sum.push_back(Eigen::Vector3d::Zero());
    count.push_back(0);
  }
  sum[it->second] += p;
  ++count[it->second];
  return it->second;
}

Cloud::Ptr VoxelCloud::Centroids() const {
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) {
    const Eigen::Vector3d c = sum[i] / count[i];
    cloud->push_back(pcl::PointXYZ(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())));
  }
  return cloud;
}

Eigen::Vector3f Centroid(const Cloud& cloud) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const pcl::PointXYZ& p : cloud) c += p.getVector3fMap();
  return cloud.empty() ? c : Eigen::Vector3f(c / static_cast<float>(cloud.size()));
}

}  // namespace p4d::segment
