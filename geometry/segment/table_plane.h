// Internal to segmentation (geometry/segment/segment.h): the table plane. The dominant plane of the static scene's
// cloud (PCL RANSAC); foreground within plane_distance_m of it is dropped before clustering, so that objects
// standing on the table are not joined through it.
#pragma once

#include <Eigen/Core>

#include "geometry/segment/scene_points.h"
#include "geometry/segment/segment.h"

namespace p4d::segment {

struct TablePlane {
  bool found = false;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // a, b, c, d: a x + b y + c z + d = 0, unit normal

  // Whether a world point lies less than distance_m above the plane (or below it).
  bool Holds(const Eigen::Vector3d& point_in_world, double distance_m) const {
    return found && plane.head<3>().dot(point_in_world) + plane[3] < distance_m;
  }
};

// The dominant plane of `cloud` (RANSAC with inlier distance plane_distance_m), oriented so that camera_centroid
// is on its positive side; found when the cloud has at least 100 points and the plane holds at
// least min_plane_fraction of them.
TablePlane FitTablePlane(const Cloud::Ptr& cloud, const SegmentOptions& options,
                         const Eigen::Vector3d& camera_centroid);

}  // namespace p4d::segment
