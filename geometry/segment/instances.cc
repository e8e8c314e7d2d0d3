#include "geometry/segment/instances.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include <flann/flann.hpp>
#include <pcl/common/transforms.h>
#include <pcl/registration/icp.h>
#include <pcl/segmentation/extract_clusters.h>

#include "core/error.h"

namespace p4d::segment {
namespace {

constexpr size_t kMaxIcpPoints = 500;  // the rigidity check's ICP registers at most this many points
constexpr int kPointsPerLeaf = 15;      // FLANN's kd-tree leaves, as pcl::KdTreeFLANN builds them
constexpr double kCellMargin = 1e-5;    // EuclideanClusters' cells: this much wider than the tolerance (rounding)

// The xyz of a cloud's points, row by row: FLANN's dataset layout.
std::vector<float> Xyz(const Cloud& cloud) {
  std::vector<float> values;
  values.reserve(cloud.size() * 3);
  for (const pcl::PointXYZ& p : cloud) values.insert(values.end(), {p.x, p.y, p.z});
  return values;
}

}  // namespace

std::vector<pcl::PointIndices> EuclideanClusters(const Cloud::Ptr& cloud, double tolerance_m) {
  const Cloud& points = *cloud;
  const int n = static_cast<int>(points.size());
  std::vector<pcl::PointIndices> clusters;
  if (n == 0) return clusters;
  // PCL hands the tolerance on as a float; its search squares it in double and keeps distances (float, FLANN's L2
  // summed x, y, z) below that square, cast to float.
  const double radius = static_cast<float>(tolerance_m);
  const float squared_radius = static_cast<float>(radius * radius);
  // Cells a little wider than the tolerance: a point's neighbours are in the 3 x 3 x 3 cells around its own. The
  // cells only choose candidates; the distance test decides (a row's end borrows from the next row's key: a few
  // candidates too many). Keys hold 2^21 cells per axis: within 2^20 cells of the world origin (15 km at 15 mm).
  const double cell_m = radius * (1 + kCellMargin);
  auto coordinate = [&](float x) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / cell_m)) + (1 << 20)) & 0x1fffff;
  };
  struct Entry {
    uint64_t cell;  // z, y, x: the cells of one row of x are consecutive keys
    int index;
    float x, y, z;
  };
  std::vector<Entry> sorted(n);
  for (int i = 0; i < n; ++i) {
    const pcl::PointXYZ& p = points[i];
    sorted[i] = {(coordinate(p.z) << 42) | (coordinate(p.y) << 21) | coordinate(p.x), i, p.x, p.y, p.z};
  }
  std::sort(sorted.begin(), sorted.end(), [](const Entry& a, const Entry& b) { return a.cell < b.cell; });
  std::vector<int> slot_of(n), cell_of(n);  // point index -> its entry; entry -> its cell (in key order)
  int cells = 0;
  for (int e = 0; e < n; ++e) {
    slot_of[sorted[e].index] = e;
    cells += e == 0 || sorted[e].cell != sorted[e - 1].cell;
    cell_of[e] = cells - 1;
  }
  // A cell's candidates: the entries of the nine rows of three cells around it, found once per cell.
  using Rows = std::array<std::pair<int, int>, 9>;
  std::vector<Rows> rows_of(cells);
  std::vector<bool> rows_found(cells, false);
  constexpr uint64_t kY = uint64_t{1} << 21, kZ = uint64_t{1} << 42;
  auto rows = [&](int e) -> const Rows& {
    const int cell = cell_of[e];
    if (rows_found[cell]) return rows_of[cell];
    rows_found[cell] = true;
    for (uint64_t dz = 0; dz < 3; ++dz) {
      for (uint64_t dy = 0; dy < 3; ++dy) {
        const uint64_t centre = sorted[e].cell + dz * kZ + dy * kY - kZ - kY;
        const auto begin = std::lower_bound(sorted.begin(), sorted.end(), centre - 1,
                                            [](const Entry& entry, uint64_t key) { return entry.cell < key; });
        const auto end = std::upper_bound(begin, sorted.end(), centre + 1,
                                          [](uint64_t key, const Entry& entry) { return key < entry.cell; });
        rows_of[cell][3 * dz + dy] = {static_cast<int>(begin - sorted.begin()), static_cast<int>(end - sorted.begin())};
      }
    }
    return rows_of[cell];
  };
  std::vector<bool> processed(n, false);
  std::vector<int> queue;
  for (int seed = 0; seed < n; ++seed) {  // seeds in index order, as PCL's: the clusters come out in its order
    if (processed[seed]) continue;
    queue.assign(1, seed);
    processed[seed] = true;
    for (size_t q = 0; q < queue.size(); ++q) {
      const int slot = slot_of[queue[q]];
      const Entry& query = sorted[slot];
      for (const auto& [begin, end] : rows(slot)) {
        for (int e = begin; e < end; ++e) {
          const Entry& candidate = sorted[e];
          if (processed[candidate.index]) continue;
          float distance = 0, diff = query.x - candidate.x;
          distance += diff * diff;
          diff = query.y - candidate.y;
          distance += diff * diff;
          diff = query.z - candidate.z;
          distance += diff * diff;
          if (!(distance < squared_radius)) continue;
          processed[candidate.index] = true;
          queue.push_back(candidate.index);
        }
      }
    }
    pcl::PointIndices cluster;
    cluster.indices.assign(queue.begin(), queue.end());
    std::sort(cluster.indices.begin(), cluster.indices.end());
    clusters.push_back(std::move(cluster));
  }
  std::sort(clusters.rbegin(), clusters.rend(), pcl::comparePointClusters);  // largest first, as PCL sorts them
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
