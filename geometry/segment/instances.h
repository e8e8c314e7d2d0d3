// Internal to segmentation (geometry/segment/segment.h): instances and their identity over time. Every frame, the
// foreground pixels of all cameras that no known body took are lifted into one world cloud, off the table plane
// and depth edges, thinned to voxels and split into Euclidean clusters (PCL); a voxel takes the identity of the
// previous frame's nearest voxel within max_motion_m, so two bodies that touch keep their own identities, and a
// cluster with no such voxel is a new instance. Each instance's cloud is registered (point-to-point ICP) to its
// cloud at its first frame every rigid_check_stride frames; one whose registered clouds do not overlap either way
// round is not rigid.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>
#include <pcl/PointIndices.h>

#include "geometry/segment/scene_points.h"
#include "geometry/segment/segment.h"
#include "geometry/segment/table_plane.h"

namespace p4d::segment {

// Per instance, what the rigidity check needs.
struct InstanceState {
  Cloud::Ptr first;  // its cloud at its first frame
  int first_frame = 0;
  int last_check = 0;
  Eigen::Matrix4f first_from_current = Eigen::Matrix4f::Identity();
  Eigen::Vector3f last_centroid = Eigen::Vector3f::Zero();
  double overlap_sum = 0;
  int checks = 0;
};

// PCL's Euclidean clusters of `cloud` (points closer than tolerance_m linked; every cluster, largest first, its
// indices sorted), as pcl::EuclideanClusterExtraction finds them — the same distances, seeds and order — with the
// neighbours searched in a grid of cells the tolerance wide instead of a kd-tree (a third of the clustering's time).
std::vector<pcl::PointIndices> EuclideanClusters(const Cloud::Ptr& cloud, double tolerance_m);

// Each query point's nearest point of a cloud: its index there and the squared distance, metres².
struct Nearest {
  std::vector<int> index;
  std::vector<float> squared;
};

// For every point of `queries`, the nearest point of `points` (not empty): the kd-tree pcl::KdTreeFLANN builds (one
// tree, 15 points a leaf, exact search), searched for all the queries in one call — the same neighbours as a
// pcl::KdTreeFLANN::nearestKSearch per query, without its cost per query (an OpenMP region and allocations each),
// which was a third of the instance labelling.
Nearest NearestPoints(const Cloud& points, const Cloud& queries);

// The share of `current`'s points within `distance` of `first` after registering it there by ICP (at most
// kMaxIcpPoints of `current`, an even subset), starting from `*first_from_current` (updated): the larger of the
// two directions' shares, so that a rigid body that comes into or goes out of view still overlaps one way.
double RigidOverlap(const Cloud::Ptr& current, const Cloud::Ptr& first, double distance,
                    Eigen::Matrix4f* first_from_current);

// Instance identities over time, and each instance's rigidity check.
class InstanceLabeller {
 public:
  explicit InstanceLabeller(int first_value) : next_value_(first_value) {}

  // The instance value of every voxel of this frame's cloud (0 = dropped: a cluster under min_cluster_points,
  // whose voxels are added to *dropped).
  std::vector<int> Label(const Cloud::Ptr& cloud, const SegmentOptions& options, int64_t* dropped);

  // Keeps this frame's labelled cloud for the next frame's identities; registers each instance seen to its first
  // frame's cloud every rigid_check_stride frames; adds instances seen for the first time to *values.
  void CheckRigidity(int f, const Cloud::Ptr& cloud, const std::vector<int>& label, const SegmentOptions& options,
                     std::map<int, SegmentValue>* values);

  // Each instance's mean overlap and rigid flag.
  void Finish(const SegmentOptions& options, std::map<int, SegmentValue>* values) const;

 private:
  int next_value_;
  std::map<int, InstanceState> states_;
  Cloud::Ptr previous_cloud_;        // the last frame's labelled voxel centroids
  std::vector<int> previous_label_;  // their instance values
};

// The foreground of `frame` that no known body took (mask 0), as instances: one world cloud of all cameras, off the
// table plane and depth edges, in voxels, labelled by `instances`; each pixel takes its voxel's value; instances seen
// for the first time join *values. Counts the voxels dropped on the plane and in small clusters in *summary.
void LabelInstances(const SegmentInputs& inputs, const TablePlane& table, SegmentFrame* frame,
                    InstanceLabeller* instances, std::map<int, SegmentValue>* values, SegmentSummary* summary);

}  // namespace p4d::segment
