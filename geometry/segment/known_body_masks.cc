#include "geometry/segment/known_body_masks.h"

#include <pcl/kdtree/kdtree_flann.h>

namespace p4d::segment {

void LabelKnownBodies(const SegmentInputs& inputs, KnownBodies* known, SegmentFrame* frame) {
  const Episode& episode = inputs.episode;
  const SegmentOptions& options = inputs.options;
  std::vector<Eigen::Vector3f> surface;
  std::vector<int> body_of;
  known->SurfaceAt(frame->f, &surface, &body_of);
  if (surface.empty()) return;
  Cloud::Ptr cloud(new Cloud);
  Eigen::Vector3f lo = surface[0], hi = surface[0];
  for (const Eigen::Vector3f& p : surface) {
    cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float d = static_cast<float>(options.known_body_distance_m);
  lo.array() -= d;
  hi.array() += d;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<int> index(1);
  std::vector<float> squared(1);
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const DepthImage& depth = frame->depths[c];
    LabelImage& mask = frame->masks[c];
    ForEachPixelPoint(
        inputs.rays[c], camera.WorldFromCamera(episode.frames[frame->f]), 1, options,
        [&](size_t i) { return depth.data[i] * camera.depth_scale_m; },
        [&](int, int, size_t i, const Eigen::Vector3d& p) {
          const Eigen::Vector3f q = p.cast<float>();
          if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) return;
          if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, squared) == 1 && squared[0] <= d * d) {
            mask.data[i] = static_cast<uint16_t>(1 + body_of[index[0]]);
          }
        });
  }
}

}  // namespace p4d::segment
