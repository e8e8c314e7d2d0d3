#include "geometry/segment/instances.h"

#include <algorithm>
#include <limits>
#include <memory>

#include <flann/flann.hpp>
#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "core/error.h"

namespace p4d::segment {
namespace {

constexpr size_t kMaxIcpPoints = 500;  // the rigidity check's ICP registers at most this many points
constexpr int kPointsPerLeaf = 15;      // FLANN's kd-tree leaves, as pcl::KdTreeFLANN builds them

// The xyz of a cloud's points (or of `indices` of them), row by row: FLANN's dataset layout.
std::vector<float> Xyz(const Cloud& cloud, const pcl::Indices* indices = nullptr) {
  std::vector<float> values;
  const size_t count = indices ? indices->size() : cloud.size();
  values.reserve(count * 3);
  for (size_t i = 0; i < count; ++i) {
    const pcl::PointXYZ& p = cloud[indices ? (*indices)[i] : i];
    values.insert(values.end(), {p.x, p.y, p.z});
  }
  return values;
}

// The search pcl::EuclideanClusterExtraction asks one radius search of per point: pcl::search::KdTree's (unsorted)
// without its cost per query (an OpenMP region, a 16-kB result set and two vectors of vectors each, half of the
// clustering's time) — the same FLANN kd-tree (one tree, 15 points a leaf, exact), searched through one reused
// result set. Not thread-safe (the clustering searches from one thread).
class LeanKdTreeSearch : public pcl::search::Search<pcl::PointXYZ> {
 public:
  LeanKdTreeSearch() : pcl::search::Search<pcl::PointXYZ>("LeanKdTreeSearch", /*sorted=*/false) {}

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override {
    input_ = cloud;
    indices_ = indices;
    data_ = Xyz(*cloud, indices.get());
    const size_t rows = data_.size() / 3;
    index_ = std::make_unique<flann::KDTreeSingleIndex<flann::L2_Simple<float>>>(
        flann::Matrix<float>(data_.data(), rows, 3), flann::KDTreeSingleIndexParams(kPointsPerLeaf));
    if (rows > 0) index_->buildIndex();
  }

  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    const size_t rows = data_.size() / 3;
    const size_t count = std::min(static_cast<size_t>(std::max(k, 0)), rows);
    k_indices.clear();
    k_sqr_distances.clear();
    if (count == 0) return 0;
    flann::KNNResultSet<float> set(count);
    const float query[3] = {point.x, point.y, point.z};
    index_->findNeighbors(set, query, flann::SearchParams(/*checks=*/-1, /*eps=*/0));
    found_.resize(count);
    k_sqr_distances.resize(count);
    set.copy(found_.data(), k_sqr_distances.data(), count, /*sorted=*/true);
    return Output(count, &k_indices);
  }

  int radiusSearch(const pcl::PointXYZ& point, double radius, pcl::Indices& k_indices,
                   std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override {
    P4D_CHECK(max_nn == 0, "LeanKdTreeSearch returns every neighbour in the radius");
    k_indices.clear();
    k_sqr_distances.clear();
    if (data_.empty()) return 0;
    const float squared_radius = static_cast<float>(radius * radius);  // what FLANN compares distances with
    if (!radius_set_ || squared_radius != squared_radius_) {
      radius_set_ = std::make_unique<flann::RadiusResultSet<float>>(squared_radius);
      squared_radius_ = squared_radius;
    }
    radius_set_->clear();
    const float query[3] = {point.x, point.y, point.z};
    index_->findNeighbors(*radius_set_, query, flann::SearchParams(/*checks=*/-1, /*eps=*/0, /*sorted=*/false));
    const size_t count = radius_set_->size();
    found_.resize(count);
    k_sqr_distances.resize(count);
    if (count > 0) radius_set_->copy(found_.data(), k_sqr_distances.data(), count, /*sorted=*/false);
    return Output(count, &k_indices);
  }

 private:
  // found_'s first `count` rows as indices of the input cloud (through indices_ when the tree holds a subset).
  int Output(size_t count, pcl::Indices* k_indices) const {
    k_indices->resize(count);
    for (size_t i = 0; i < count; ++i) {
      (*k_indices)[i] = indices_ ? (*indices_)[found_[i]] : static_cast<pcl::index_t>(found_[i]);
    }
    return static_cast<int>(count);
  }

  std::vector<float> data_;
  std::unique_ptr<flann::KDTreeSingleIndex<flann::L2_Simple<float>>> index_;
  mutable std::unique_ptr<flann::RadiusResultSet<float>> radius_set_;  // reused while the radius stays the same
  mutable float squared_radius_ = 0;
  mutable std::vector<size_t> found_;
};

}  // namespace

std::vector<pcl::PointIndices> EuclideanClusters(const Cloud::Ptr& cloud, double tolerance_m) {
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
  extraction.setClusterTolerance(tolerance_m);
  extraction.setMinClusterSize(1);
  extraction.setMaxClusterSize(std::numeric_limits<int>::max());
  extraction.setSearchMethod(pcl::search::Search<pcl::PointXYZ>::Ptr(new LeanKdTreeSearch));
  extraction.setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  extraction.extract(clusters);
  return clusters;
}

Nearest NearestPoints(const Cloud& points, const Cloud& queries) {
  P4D_CHECK(!points.empty(), "NearestPoints needs points to search");
  std::vector<float> data = Xyz(points), query = Xyz(queries);
  flann::Index<flann::L2_Simple<float>> index(flann::Matrix<float>(data.data(), points.size(), 3),
                                              flann::KDTreeSingleIndexParams(kPointsPerLeaf));
  index.buildIndex();
  Nearest nearest;
  nearest.index.resize(queries.size());
  nearest.squared.resize(queries.size());
  if (queries.empty()) return nearest;
  flann::Matrix<int> index_out(nearest.index.data(), queries.size(), 1);
  flann::Matrix<float> squared_out(nearest.squared.data(), queries.size(), 1);
  index.knnSearch(flann::Matrix<float>(query.data(), queries.size(), 3), index_out, squared_out, 1,
                  flann::SearchParams(/*checks=*/-1, /*eps=*/0));
  return nearest;
}

double RigidOverlap(const Cloud::Ptr& current, const Cloud::Ptr& first, double distance,
                    Eigen::Matrix4f* first_from_current) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  // The pose needs no more than kMaxIcpPoints of the current cloud (an even subset); the overlap uses all of it.
  Cloud::Ptr source = current;
  if (current->size() > kMaxIcpPoints) {
    source.reset(new Cloud);
    const size_t step = (current->size() + kMaxIcpPoints - 1) / kMaxIcpPoints;
    for (size_t i = 0; i < current->size(); i += step) source->push_back((*current)[i]);
  }
  icp.setInputSource(source);
  icp.setInputTarget(first);
  icp.setMaxCorrespondenceDistance(4 * distance);
  icp.setMaximumIterations(30);
  Cloud subset_aligned;
  icp.align(subset_aligned, *first_from_current);
  *first_from_current = icp.getFinalTransformation();
  Cloud aligned;
  pcl::transformPointCloud(*current, aligned, *first_from_current);
  // Either way round: a rigid body that comes into view (a drawer opening) or goes out of view (a gripper closing
  // on a cube) still overlaps in one direction; an articulated one in neither.
  auto share_near = [distance](const Cloud::Ptr& from, const Cloud::Ptr& to) {
    if (from->empty() || to->empty()) return 0.0;
    const Nearest nearest = NearestPoints(*to, *from);
    const auto near = std::count_if(nearest.squared.begin(), nearest.squared.end(),
                                    [&](float squared) { return squared <= distance * distance; });
    return static_cast<double>(near) / from->size();
  };
  const Cloud::Ptr registered(new Cloud(aligned));
  return std::max(share_near(registered, first), share_near(first, registered));
}

std::vector<int> InstanceLabeller::Label(const Cloud::Ptr& cloud, const SegmentOptions& options, int64_t* dropped) {
  std::vector<int> label(cloud->size(), 0);
  if (cloud->empty()) return label;
  const std::vector<pcl::PointIndices> clusters = EuclideanClusters(cloud, options.cluster_tolerance_m);
  // Identities from the previous frame's nearest labelled point.
  const bool have_previous = previous_cloud_ && !previous_cloud_->empty();
  const Nearest previous = have_previous ? NearestPoints(*previous_cloud_, *cloud) : Nearest{};
  const float reach = static_cast<float>(options.max_motion_m);
  for (const pcl::PointIndices& cluster : clusters) {
    if (static_cast<int>(cluster.indices.size()) < options.min_cluster_points) {
      *dropped += cluster.indices.size();
      continue;
    }
    std::vector<int> inherited;
    for (int k : cluster.indices) {
      int from = 0;
      if (have_previous && previous.squared[k] <= reach * reach) from = previous_label_[previous.index[k]];
      label[k] = from;
      if (from > 0) inherited.push_back(k);
    }
    if (inherited.empty()) {
      const int value = next_value_++;
      for (int k : cluster.indices) label[k] = value;
      continue;
    }
    // Points with no identity of their own take that of the nearest point of the cluster that has one.
    Cloud known_points, unknown_points;
    std::vector<int> unknown;
    for (int k : cluster.indices) {
      if (label[k] != 0) continue;
      unknown.push_back(k);
      unknown_points.push_back((*cloud)[k]);
    }
    if (unknown.empty()) continue;
    for (int k : inherited) known_points.push_back((*cloud)[k]);
    const Nearest within = NearestPoints(known_points, unknown_points);
    for (size_t u = 0; u < unknown.size(); ++u) label[unknown[u]] = label[inherited[within.index[u]]];
  }
  return label;
}

void InstanceLabeller::CheckRigidity(int f, const Cloud::Ptr& cloud, const std::vector<int>& label,
                                     const SegmentOptions& options, std::map<int, SegmentValue>* values) {
  std::map<int, Cloud::Ptr> by_value;
  previous_cloud_.reset(new Cloud);
  previous_label_.clear();
  for (size_t k = 0; k < cloud->size(); ++k) {
    if (label[k] <= 0) continue;
    auto& part = by_value[label[k]];
    if (!part) part.reset(new Cloud);
    part->push_back((*cloud)[k]);
    previous_cloud_->push_back((*cloud)[k]);
    previous_label_.push_back(label[k]);
  }
  for (auto& [value, part] : by_value) {
    auto [it, inserted] = states_.emplace(value, InstanceState{});
    InstanceState& state = it->second;
    const Eigen::Vector3f centroid = Centroid(*part);
    if (inserted) {
      state.first = part;
      state.first_frame = f;
      state.last_check = f;
      state.last_centroid = centroid;
      SegmentValue& v = (*values)[value];
      v.value = value;
      v.label = "object";
      v.first_frame = f;
      continue;
    }
    if (f - state.last_check < options.rigid_check_stride) continue;
    // Start from the last registration, moved by the centroid's shift since then.
    Eigen::Matrix4f guess = state.first_from_current;
    guess.block<3, 1>(0, 3) -= guess.block<3, 3>(0, 0) * (centroid - state.last_centroid);
    state.first_from_current = guess;
    state.overlap_sum += RigidOverlap(part, state.first, options.rigid_distance_m, &state.first_from_current);
    ++state.checks;
    state.last_check = f;
    state.last_centroid = centroid;
  }
}

void InstanceLabeller::Finish(const SegmentOptions& options, std::map<int, SegmentValue>* values) const {
  for (const auto& [value, state] : states_) {
    SegmentValue& v = (*values)[value];
    v.rigid_overlap = state.checks == 0 ? 1 : state.overlap_sum / state.checks;
    v.rigid = v.rigid_overlap >= options.min_rigid_overlap;
  }
}

void LabelInstances(const SegmentInputs& inputs, const TablePlane& table, SegmentFrame* frame,
                    InstanceLabeller* instances, std::map<int, SegmentValue>* values, SegmentSummary* summary) {
  const Episode& episode = inputs.episode;
  const SegmentOptions& options = inputs.options;
  const int num_cameras = episode.num_cameras();
  std::vector<PixelRef> refs;
  VoxelCloud grid;
  int64_t plane_voxels_dropped = 0;
  for (int c = 0; c < num_cameras; ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const int width = camera.intrinsics.width, height = camera.intrinsics.height;
    const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[frame->f]);
    const std::vector<uint16_t>& depth = frame->depths[c].data;
    const cv::Mat& foreground = frame->foreground[c];
    const LabelImage& mask = frame->masks[c];
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const size_t i = static_cast<size_t>(v) * width + u;
        if (!foreground.data[i] || mask.data[i] != 0) continue;
        if (OnDepthEdge(depth, width, height, u, v)) continue;
        Eigen::Vector3d p;
        if (!PixelPoint(inputs.rays[c], world_from_camera, u, v, depth[i] * camera.depth_scale_m, &p)) continue;
        if (table.Holds(p, options.plane_distance_m)) {
          ++plane_voxels_dropped;
          continue;
        }
        refs.push_back({c, static_cast<int>(i)});
        grid.voxel_of_pixel.push_back(grid.Add(p, options.voxel_size_m));
      }
    }
  }
  summary->dropped_plane += plane_voxels_dropped;
  const Cloud::Ptr cloud = grid.Centroids();
  const std::vector<int> label = instances->Label(cloud, options, &summary->dropped_small_clusters);
  // Pixels take their voxel's value.
  for (size_t r = 0; r < refs.size(); ++r) {
    frame->masks[refs[r].camera].data[refs[r].index] = static_cast<uint16_t>(label[grid.voxel_of_pixel[r]]);
  }
  instances->CheckRigidity(frame->f, cloud, label, options, values);
}

}  // namespace p4d::segment
