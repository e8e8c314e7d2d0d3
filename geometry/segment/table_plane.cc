#include "geometry/segment/table_plane.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

namespace p4d::segment {
namespace {

constexpr size_t kMinPlaneCloudPoints = 100;  // a smaller static cloud has no plane
constexpr int kRansacIterations = 1000;

}  // namespace

TablePlane FitTablePlane(const Cloud::Ptr& cloud, const SegmentOptions& options,
                         const Eigen::Vector3d& camera_centroid) {
  TablePlane table;
  if (cloud->size() < kMinPlaneCloudPoints) return table;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(options.plane_distance_m);
  sac.setMaxIterations(kRansacIterations);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4 ||
      inliers.indices.size() < options.min_plane_fraction * static_cast<double>(cloud->size())) {
    return table;
  }
  Eigen::Vector4d p(coefficients.values[0], coefficients.values[1], coefficients.values[2], coefficients.values[3]);
  p /= p.head<3>().norm();
  if (p.head<3>().dot(camera_centroid) + p[3] < 0) p = -p;
  table.found = true;
  table.plane = p;
  return table;
}

}  // namespace p4d::segment
