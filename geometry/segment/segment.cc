#include "geometry/segment/segment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <limits>

#include <octomap/OcTree.h>
#include <opencv2/imgproc.hpp>
#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/image.h"
#include "geometry/masks_file.h"
#include "geometry/segment/moving_background.h"

namespace p4d {
namespace fs = std::filesystem;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

void SegmentOptions::Check() const {
  CheckFields(*this, "SegmentOptions");
  CheckOption(max_depth_m > min_depth_m, "SegmentOptions", "max_depth_m", max_depth_m, "must be > min_depth_m");
  CheckOption(cluster_tolerance_m > voxel_size_m, "SegmentOptions", "cluster_tolerance_m", cluster_tolerance_m,
              "must be > voxel_size_m");
}

namespace {

constexpr double kForegroundNoiseSigmas = 3;  // a moving camera's foreground margin widens by this many sigma
constexpr size_t kMaxIcpPoints = 500;  // the rigidity check's ICP registers at most this many points
constexpr double kEdgeJumpRel = 0.03;  // a pixel is on a depth edge when its 3 x 3 depth range exceeds this x depth

// Per pixel, the quantile of its valid depths over evenly sampled frames; 0 where it never had depth.
std::vector<double> BackgroundDepth(const Episode& episode, int c, const SegmentOptions& options, int model_frames,
                                    Progress* progress) {
  const RigCamera& camera = episode.rig.cameras[c];
  const size_t pixels = static_cast<size_t>(camera.intrinsics.width) * camera.intrinsics.height;
  const int frames = episode.num_frames();
  std::vector<std::vector<uint16_t>> samples(model_frames);
  for (int k = 0; k < model_frames; ++k) {
    const int f = static_cast<int>(static_cast<int64_t>(k) * frames / model_frames);
    samples[k] = LoadFrameDepth(episode, c, f).data;
    ProgressAdvance(progress);
  }
  std::vector<double> background_m(pixels, 0);
  std::vector<uint16_t> values;
  for (size_t i = 0; i < pixels; ++i) {
    values.clear();
    for (int k = 0; k < model_frames; ++k) {
      if (samples[k][i] != 0) values.push_back(samples[k][i]);
    }
    if (values.empty()) continue;
    const size_t rank = std::min(values.size() - 1, static_cast<size_t>(std::floor(
                                                        options.background_quantile * (values.size() - 1) + 0.5)));
    std::nth_element(values.begin(), values.begin() + rank, values.end());
    background_m[i] = values[rank] * camera.depth_scale_m;
  }
  return background_m;
}

bool OnDepthEdge(const std::vector<uint16_t>& depth, int width, int height, int u, int v) {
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
bool PixelPoint(const RayTable& rays, const Eigen::Isometry3d& world_from_camera, int u, int v, double z,
                Eigen::Vector3d* point_in_world) {
  const float x = rays.x(u, v), y = rays.y(u, v);
  if (!std::isfinite(x)) return false;
  *point_in_world = world_from_camera * Eigen::Vector3d(x * z, y * z, z);
  return true;
}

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
  void Finish() {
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
  void Dilate() {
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
  // Foreground: in space the static map saw free, or that was occupied and became free (a body that moved away);
  // not near a still-occupied voxel, not unknown.
  bool SeenFree(const Eigen::Vector3d& p) const {
    octomap::OcTreeKey key;
    if (!tree->coordToKeyChecked(p.x(), p.y(), p.z(), key)) return false;
    const uint64_t packed = Pack(key);
    if (near_occupied.count(packed)) return false;
    if (freed.count(packed)) return true;
    const octomap::OcTreeNode* node = tree->search(key);
    return node != nullptr && !tree->isNodeOccupied(node);
  }
};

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

// Space the static map holds occupied but that frames of the octomap cameras see through (their rays pass it more
// than two voxels before the surface they hit, in two frames at least): what stood there at the start has moved.
// Every fourth pixel of every row and column.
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

// The dominant plane of the static scene (RANSAC), oriented so that the cameras are on its positive side.
bool FitTablePlane(const Cloud::Ptr& cloud, const SegmentOptions& options, const Eigen::Vector3d& camera_centroid,
                   Eigen::Vector4d* plane) {
  if (cloud->size() < 100) return false;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(options.plane_distance_m);
  sac.setMaxIterations(1000);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4 ||
      inliers.indices.size() < options.min_plane_fraction * static_cast<double>(cloud->size())) {
    return false;
  }
  Eigen::Vector4d p(coefficients.values[0], coefficients.values[1], coefficients.values[2], coefficients.values[3]);
  p /= p.head<3>().norm();
  if (p.head<3>().dot(camera_centroid) + p[3] < 0) p = -p;
  *plane = p;
  return true;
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

  int Add(const Eigen::Vector3d& p, double voxel_m) {
    const auto key = [&](double x) { return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / voxel_m)) + (1 << 20)) & 0x1fffff; };
    const uint64_t k = (key(p.x()) << 42) | (key(p.y()) << 21) | key(p.z());
    auto [it, inserted] = index_of.emplace(k, static_cast<int>(sum.size()));
    if (inserted) {
      sum.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += p;
    ++count[it->second];
    return it->second;
  }
  Cloud::Ptr Centroids() const {
    Cloud::Ptr cloud(new Cloud);
    cloud->reserve(sum.size());
    for (size_t i = 0; i < sum.size(); ++i) {
      const Eigen::Vector3d c = sum[i] / count[i];
      cloud->push_back(pcl::PointXYZ(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())));
    }
    return cloud;
  }
};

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

Eigen::Vector3f Centroid(const Cloud& cloud) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const pcl::PointXYZ& p : cloud) c += p.getVector3fMap();
  return cloud.empty() ? c : Eigen::Vector3f(c / static_cast<float>(cloud.size()));
}

// The share of `current`'s points within `distance` of `first` after registering it there by ICP, starting from
// `*first_from_current` (updated).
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
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(to);
    std::vector<int> index(1);
    std::vector<float> squared(1);
    int near = 0;
    for (const pcl::PointXYZ& p : *from) {
      if (tree.nearestKSearch(p, 1, index, squared) == 1 && squared[0] <= distance * distance) ++near;
    }
    return from->empty() ? 0.0 : static_cast<double>(near) / from->size();
  };
  const Cloud::Ptr registered(new Cloud(aligned));
  return std::max(share_near(registered, first), share_near(first, registered));
}


// Gives every pixel within known_body_distance_m of a known body's surface that body's value (1 + its index).
void LabelKnownBodies(const Episode& episode, const std::vector<RayTable>& rays, int f, const SegmentOptions& options,
                      KnownBodies* known, const std::vector<DepthImage>& depths, std::vector<LabelImage>* masks) {
  std::vector<Eigen::Vector3f> surface;
  std::vector<int> body_of;
  known->SurfaceAt(f, &surface, &body_of);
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
    ForEachPixelPoint(
        rays[c], camera.WorldFromCamera(episode.frames[f]), 1, options,
        [&](size_t i) { return depths[c].data[i] * camera.depth_scale_m; },
        [&](int, int, size_t i, const Eigen::Vector3d& p) {
          const Eigen::Vector3f q = p.cast<float>();
          if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) return;
          if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, squared) == 1 && squared[0] <= d * d) {
            (*masks)[c].data[i] = static_cast<uint16_t>(1 + body_of[index[0]]);
          }
        });
  }
}

// Instance identities over time, and each instance's rigidity check.
class InstanceLabeller {
 public:
  explicit InstanceLabeller(int first_value) : next_value_(first_value) {}

  // The instance value of every voxel of this frame's cloud (0 = dropped: a cluster under min_cluster_points,
  // whose voxels are added to *dropped).
  std::vector<int> Label(const Cloud::Ptr& cloud, const SegmentOptions& options, int64_t* dropped) {
    std::vector<int> label(cloud->size(), 0);
    if (cloud->empty()) return label;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr search(new pcl::search::KdTree<pcl::PointXYZ>);
    search->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(options.cluster_tolerance_m);
    extraction.setMinClusterSize(1);
    extraction.setMaxClusterSize(std::numeric_limits<int>::max());
    extraction.setSearchMethod(search);
    extraction.setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    extraction.extract(clusters);
    // Identities from the previous frame's nearest labelled point.
    pcl::KdTreeFLANN<pcl::PointXYZ> previous_tree;
    const bool have_previous = previous_cloud_ && !previous_cloud_->empty();
    if (have_previous) previous_tree.setInputCloud(previous_cloud_);
    std::vector<int> index(1);
    std::vector<float> squared(1);
    const float reach = static_cast<float>(options.max_motion_m);
    for (const pcl::PointIndices& cluster : clusters) {
      if (static_cast<int>(cluster.indices.size()) < options.min_cluster_points) {
        *dropped += cluster.indices.size();
        continue;
      }
      std::vector<int> inherited;
      for (int k : cluster.indices) {
        int from = 0;
        if (have_previous && previous_tree.nearestKSearch((*cloud)[k], 1, index, squared) == 1 &&
            squared[0] <= reach * reach) {
          from = previous_label_[index[0]];
        }
        label[k] = from;
        if (from > 0) inherited.push_back(k);
      }
      if (inherited.empty()) {
        const int value = next_value_++;
        for (int k : cluster.indices) label[k] = value;
        continue;
      }
      // Points with no identity of their own take that of the nearest point of the cluster that has one.
      Cloud::Ptr known_points(new Cloud);
      for (int k : inherited) known_points->push_back((*cloud)[k]);
      pcl::KdTreeFLANN<pcl::PointXYZ> within;
      within.setInputCloud(known_points);
      for (int k : cluster.indices) {
        if (label[k] != 0) continue;
        if (within.nearestKSearch((*cloud)[k], 1, index, squared) == 1) label[k] = label[inherited[index[0]]];
      }
    }
    return label;
  }

  // Keeps this frame's labelled cloud for the next frame's identities; registers each instance seen to its first
  // frame's cloud every rigid_check_stride frames; adds instances seen for the first time to *values.
  void CheckRigidity(int f, const Cloud::Ptr& cloud, const std::vector<int>& label, const SegmentOptions& options,
                     std::map<int, SegmentValue>* values) {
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

  // Each instance's mean overlap and rigid flag.
  void Finish(const SegmentOptions& options, std::map<int, SegmentValue>* values) const {
    for (const auto& [value, state] : states_) {
      SegmentValue& v = (*values)[value];
      v.rigid_overlap = state.checks == 0 ? 1 : state.overlap_sum / state.checks;
      v.rigid = v.rigid_overlap >= options.min_rigid_overlap;
    }
  }

 private:
  int next_value_;
  std::map<int, InstanceState> states_;
  Cloud::Ptr previous_cloud_;        // the last frame's labelled voxel centroids
  std::vector<int> previous_label_;  // their instance values
};

// Pixels without depth (sensor holes, which gather at depth edges) cannot be labelled from depth. A hole that has
// depth on both sides within kHoleReach pixels (along a row, a column or a diagonal) is a hole in a seen surface,
// not the edge of empty space: it takes the most common value (background included) of the nearest ring of pixels
// around it that have depth, so a body's mask does not shrink at its holes.
void FillDepthHoles(const DepthImage& depth_image, LabelImage* mask) {
  constexpr int kHoleReach = 3;
  const int width = mask->width, height = mask->height;
  const std::vector<uint16_t> labelled = mask->data;
  const std::vector<uint16_t>& depth = depth_image.data;
  auto has_depth = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < width && y < height && depth[static_cast<size_t>(y) * width + x] != 0;
  };
  // Only holes with a labelled pixel within reach can change (a vote among background pixels keeps 0).
  cv::Mat labelled_near(height, width, CV_8UC1);
  for (size_t i = 0; i < labelled.size(); ++i) labelled_near.data[i] = labelled[i] != 0 ? 1 : 0;
  cv::dilate(labelled_near, labelled_near,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kHoleReach + 1, 2 * kHoleReach + 1)));
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t i = static_cast<size_t>(v) * width + u;
      if (depth[i] != 0 || !labelled_near.data[i]) continue;
      bool enclosed = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}, std::pair{1, -1}}) {
        bool plus = false, minus = false;
        for (int r = 1; r <= kHoleReach; ++r) {
          plus = plus || has_depth(u + r * dx, v + r * dy);
          minus = minus || has_depth(u - r * dx, v - r * dy);
        }
        enclosed = enclosed || (plus && minus);
      }
      if (!enclosed) continue;
      for (int r = 1; r <= kHoleReach; ++r) {
        std::map<uint16_t, int> votes;
        for (int y = v - r; y <= v + r; ++y) {
          for (int x = u - r; x <= u + r; ++x) {
            if (std::max(std::abs(x - u), std::abs(y - v)) != r || !has_depth(x, y)) continue;
            ++votes[labelled[static_cast<size_t>(y) * width + x]];
          }
        }
        if (votes.empty()) continue;
        int best = 0;
        for (const auto& [value, count] : votes) {
          if (count > best) {
            best = count;
            mask->data[i] = value;
          }
        }
        break;
      }
    }
  }
}

// What the frames are segmented against: the per-pixel background depth of fixed cameras, the occupancy map of the
// static scene (cameras segmented through it), and the table plane.
struct StaticScene {
  std::vector<bool> use_octomap;                 // per camera
  std::vector<std::unique_ptr<MovingBackground>> moving;  // per moving camera segmented by depth, else null
  std::vector<std::vector<double>> background_m;  // per fixed camera: background depth per pixel, metres, 0 = none
  StaticMap map;
  bool plane_found = false;
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();  // a, b, c, d: a x + b y + c z + d = 0
};

// Cleans up after a run interrupted while moving its masks into place, and refuses to overwrite masks. Returns which
// cameras are segmented through the occupancy map (all with --foreground octomap, none otherwise).
std::vector<bool> PrepareOutput(const Episode& episode, const SegmentOptions& options, const std::string& out_folder,
                                const fs::path& incomplete) {
  const int num_cameras = episode.num_cameras();
  // An earlier run stopped while moving its finished masks into place: they are ours and incomplete as a set.
  if (fs::exists(incomplete)) {
    for (const RigCamera& camera : episode.rig.cameras) fs::remove_all(fs::path(out_folder) / camera.name / "mask");
    fs::remove(fs::path(out_folder) / "masks.yaml");
    fs::remove(incomplete);
  }
  std::vector<bool> use_octomap(num_cameras, false);
  for (int c = 0; c < num_cameras; ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    use_octomap[c] = options.foreground == ForegroundMethod::kOctomap;
    if (fs::exists(fs::path(out_folder) / camera.name / "mask")) {
      throw InputError((fs::path(out_folder) / camera.name / "mask").string(), "masks",
                       "no masks there yet (existing masks are never overwritten)", "a mask folder");
    }
  }
  if (fs::exists(fs::path(out_folder) / "masks.yaml")) {
    throw InputError((fs::path(out_folder) / "masks.yaml").string(), "masks.yaml",
                     "no masks.yaml there yet (it is never overwritten)", "a file");
  }
  return use_octomap;
}

// The static scene (see StaticScene): fixed cameras' background depth over the model frames; the occupancy map
// from the fixed cameras' backgrounds, or from the first octomap_frames of every camera when all of them move, with
// the freed space; the table plane fitted to the static scene's cloud.
void BuildStaticScene(const Episode& episode, const SegmentOptions& options, const std::vector<RayTable>& rays,
                      int model_frames, StaticScene* scene, SegmentSummary* summary, Progress* progress) {
  const int num_cameras = episode.num_cameras(), frames = episode.num_frames();
  const std::vector<bool>& use_octomap = scene->use_octomap;
  const bool need_octomap = std::find(use_octomap.begin(), use_octomap.end(), true) != use_octomap.end();
  bool any_fixed = false;
  for (const RigCamera& camera : episode.rig.cameras) any_fixed = any_fixed || !camera.is_moving();
  std::vector<std::vector<double>>& background_m = scene->background_m;
  StaticMap& static_map = scene->map;
  background_m.resize(num_cameras);
  scene->moving.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    if (!episode.rig.cameras[c].is_moving()) {
      background_m[c] = BackgroundDepth(episode, c, options, model_frames, progress);
    } else if (!use_octomap[c]) {
      const MovingBackgroundOptions moving{options.moving_reference_frames, options.moving_quantile,
                                           options.moving_window_px, options.min_depth_m, options.max_depth_m};
      scene->moving[c] = std::make_unique<MovingBackground>(episode, c, rays[c], moving);
      summary->depth_noise_at_1m_m.push_back(scene->moving[c]->noise().at_1m_m);
      summary->depth_noise_floor_m.push_back(scene->moving[c]->noise().floor_m);
      continue;
    }
    summary->depth_noise_at_1m_m.push_back(0);
    summary->depth_noise_floor_m.push_back(0);
  }
  Cloud::Ptr static_cloud(new Cloud);
  Eigen::Vector3d camera_centroid = Eigen::Vector3d::Zero();
  {
    VoxelCloud grid;
    auto add_static = [&](const std::vector<double>& depth_m, int c, const Eigen::Isometry3d& world_from_camera) {
      ForEachPixelPoint(rays[c], world_from_camera, 2, options, [&](size_t i) { return depth_m[i]; },
                        [&](int, int, size_t, const Eigen::Vector3d& p) { grid.Add(p, 2 * options.voxel_size_m); });
      if (static_map.tree) InsertDepth(depth_m, rays[c], world_from_camera, options, static_map.tree.get());
    };
    if (need_octomap) static_map.tree = std::make_unique<octomap::OcTree>(options.octomap_resolution_m);
    for (int c = 0; c < num_cameras; ++c) {
      const RigCamera& camera = episode.rig.cameras[c];
      camera_centroid += camera.WorldFromCamera(episode.frames[0]).translation() / num_cameras;
      if (any_fixed) {
        if (!camera.is_moving()) add_static(background_m[c], c, *camera.static_world_from_camera);
        continue;
      }
      // Every camera moves: the first frames of all of them are the static scene.
      for (int f = 0; f < std::min(frames, options.octomap_frames); ++f) {
        const DepthImage depth = LoadFrameDepth(episode, c, f);
        std::vector<double> depth_m(depth.data.size());
        for (size_t i = 0; i < depth_m.size(); ++i) depth_m[i] = depth.data[i] * camera.depth_scale_m;
        add_static(depth_m, c, camera.WorldFromCamera(episode.frames[f]));
      }
    }
    if (static_map.tree) {
      static_map.tree->updateInnerOccupancy();
      static_map.Finish();
      if (options.octomap_freed) {
        FindFreedSpace(episode, rays, use_octomap, options, &static_map, progress);
        summary->octomap_freed_voxels = static_cast<int64_t>(static_map.freed.size());
      }
      for (auto it = static_map.tree->begin_leafs(), end = static_map.tree->end_leafs(); it != end; ++it) {
        summary->octomap_voxels += static_map.tree->isNodeOccupied(*it);
      }
    }
    static_cloud = grid.Centroids();
  }
  scene->plane_found = options.instances && FitTablePlane(static_cloud, options, camera_centroid, &scene->plane);
  summary->plane_found = scene->plane_found;
  if (scene->plane_found) summary->plane = {scene->plane[0], scene->plane[1], scene->plane[2], scene->plane[3]};
}

// A moving camera's foreground at frame f: pixels in front of the background its reference frames give, by more
// than margin_m + margin_rel x depth + 3 sigma of the depth noise measured against that background.
void MovingForeground(const MovingBackground& moving, const SegmentOptions& options, int f, const DepthImage& depth,
                      double depth_scale_m, cv::Mat* foreground) {
  const cv::Mat background = moving.At(f);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const double z = depth.at(u, v) * depth_scale_m;
      if (z < options.min_depth_m || z > options.max_depth_m) continue;
      const double b = background.at<float>(v / 2, u / 2);
      if (b <= 0) continue;  // no reference saw that part of the scene: unknown, not foreground
      const double limit =
          b - options.margin_m - options.margin_rel * b - kForegroundNoiseSigmas * moving.noise().Sigma(b);
      if (z < limit) foreground->at<uint8_t>(v, u) = 1;
    }
  }
}

// Camera c's foreground at frame f: pixels in front of the background depth, or in space the occupancy map saw
// free; opened by opening_px.
cv::Mat Foreground(const Episode& episode, const SegmentOptions& options, const StaticScene& scene,
                   const RayTable& rays, int c, int f, const DepthImage& depth, const cv::Mat& kernel) {
  const RigCamera& camera = episode.rig.cameras[c];
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  const size_t pixels = static_cast<size_t>(width) * height;
  const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[f]);
  cv::Mat m(height, width, CV_8UC1, cv::Scalar(0));
  if (scene.moving[c] != nullptr) {
    MovingForeground(*scene.moving[c], options, f, depth, camera.depth_scale_m, &m);
    if (options.opening_px > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
    return m;
  }
  for (size_t i = 0; i < pixels; ++i) {
    if (depth.data[i] == 0) continue;
    const double z = depth.data[i] * camera.depth_scale_m;
    if (z < options.min_depth_m || z > options.max_depth_m) continue;
    if (scene.use_octomap[c]) {
      Eigen::Vector3d p;
      const int u = static_cast<int>(i % width), v = static_cast<int>(i / width);
      if (PixelPoint(rays, world_from_camera, u, v, z, &p) && scene.map.SeenFree(p)) m.data[i] = 1;
    } else {
      // No background depth (always empty there before): anything that appears is in front of it.
      const double b = scene.background_m[c][i];
      const double limit = b > 0 ? b - options.margin_m - options.margin_rel * b
                                 : std::numeric_limits<double>::infinity();
      if (z < limit) m.data[i] = 1;
    }
  }
  if (options.opening_px > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
  return m;
}

// The foreground that no known body took, as instances: one world cloud of all cameras, off the table plane and
// depth edges, in voxels, clustered with identities kept over time; each pixel takes its voxel's value.
void LabelInstances(const Episode& episode, const SegmentOptions& options, const StaticScene& scene,
                    const std::vector<RayTable>& rays, int f, const std::vector<DepthImage>& depths,
                    const std::vector<cv::Mat>& foreground, InstanceLabeller* instances,
                    std::map<int, SegmentValue>* values, std::vector<LabelImage>* masks, SegmentSummary* summary) {
  const int num_cameras = episode.num_cameras();
  const Eigen::Vector4d& plane = scene.plane;
  std::vector<PixelRef> refs;
  VoxelCloud grid;
  int64_t plane_voxels_dropped = 0;
  for (int c = 0; c < num_cameras; ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const int width = camera.intrinsics.width, height = camera.intrinsics.height;
    const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[f]);
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const size_t i = static_cast<size_t>(v) * width + u;
        if (!foreground[c].data[i] || (*masks)[c].data[i] != 0) continue;
        if (OnDepthEdge(depths[c].data, width, height, u, v)) continue;
        Eigen::Vector3d p;
        if (!PixelPoint(rays[c], world_from_camera, u, v, depths[c].data[i] * camera.depth_scale_m, &p)) continue;
        if (scene.plane_found && plane.head<3>().dot(p) + plane[3] < options.plane_distance_m) {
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
    (*masks)[refs[r].camera].data[refs[r].index] = static_cast<uint16_t>(label[grid.voxel_of_pixel[r]]);
  }
  instances->CheckRigidity(f, cloud, label, options, values);
}

// The mask file of frame f: its frame number, six digits at least.
std::string MaskName(const Episode& episode, int f) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(episode.frames[f]));
  return name;
}

// Counts each value's pixels (and the frames it is seen in) in frame f's masks and writes them under the cameras'
// temporary folders.
void CountAndSave(const Episode& episode, int f, const std::vector<LabelImage>& masks,
                  const std::vector<fs::path>& temp_folders, std::map<int, SegmentValue>* values,
                  std::vector<int64_t>* foreground_pixels, std::map<int, std::set<int>>* frames_seen_out) {
  std::map<int, std::set<int>>& frames_seen = *frames_seen_out;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    std::set<uint16_t> seen;
    for (uint16_t value : masks[c].data) {
      if (value == 0) continue;
      seen.insert(value);
      ++(*foreground_pixels)[c];
      auto it = values->find(value);
      if (it == values->end()) {  // the single foreground value (no instances)
        it = values->emplace(value, SegmentValue{}).first;
        it->second.value = value;
        it->second.label = "object";
        it->second.rigid = false;
        it->second.first_frame = f;
      }
      ++it->second.pixels;
      if (it->second.first_frame < 0) it->second.first_frame = f;
    }
    for (uint16_t value : seen) frames_seen[value].insert(f);
    SaveLabelPng(masks[c], (temp_folders[c] / MaskName(episode, f)).string(), kPngCompressionFast);
  }
  for (auto& [value, frames] : frames_seen) (*values)[value].frames = static_cast<int>(frames.size());
}

// Instances seen in fewer than min_instance_frames frames are noise: their pixels return to the background (the
// saved masks are rewritten) and they leave the values.
void DropShortInstances(const Episode& episode, const SegmentOptions& options, const std::vector<fs::path>& temp_folders,
                        std::map<int, SegmentValue>* values, std::vector<int64_t>* foreground_pixels,
                        SegmentSummary* summary) {
  std::set<int> dropped;
  for (const auto& [value, v] : *values) {
    if (v.label == "object" && v.pixels > 0 && v.frames < options.min_instance_frames) dropped.insert(value);
  }
  if (dropped.empty()) return;
  for (int f = 0; f < episode.num_frames(); ++f) {
    for (int c = 0; c < episode.num_cameras(); ++c) {
      const std::string path = (temp_folders[c] / MaskName(episode, f)).string();
      LabelImage mask = LoadLabelImage(path);
      bool changed = false;
      for (uint16_t& value : mask.data) {
        if (value != 0 && dropped.count(value)) {
          value = 0;
          --(*foreground_pixels)[c];
          changed = true;
        }
      }
      if (changed) SaveLabelPng(mask, path, kPngCompressionFast);
    }
  }
  for (int value : dropped) values->erase(value);
  summary->dropped_short_instances = static_cast<int>(dropped.size());
}

// The finished output: masks.yaml last, after the mask folders, so that a complete output has both; the renames
// are not one atomic step, so a marker says they are under way until masks.yaml is written.
void WriteOutput(const Episode& episode, const SegmentOptions& options, const std::map<int, SegmentValue>& values,
                 const std::vector<fs::path>& temp_folders, const std::vector<int64_t>& foreground_pixels,
                 const std::string& out_folder, const fs::path& incomplete, SegmentSummary* summary) {
  MasksFile masks_file;
  masks_file.comment = "written by p4d segment: known bodies, then instances (rigid: moves as one body)";
  for (const auto& [value, v] : values) {
    if (v.pixels == 0) continue;
    MaskValueInfo info;
    info.value = value;
    info.label = v.label == "robot" ? MaskLabel::kRobot : MaskLabel::kObject;
    info.body = v.body;
    info.rigid = v.rigid;
    info.first_frame = v.first_frame;
    info.pixels = v.pixels;
    if (v.label == "object" && options.instances) info.rigid_overlap = v.rigid_overlap;
    masks_file.values.push_back(info);
    summary->values.push_back(v);
  }
  WriteFileAtomically(incomplete.string(), "p4d segment is moving its masks into place\n");
  for (int c = 0; c < episode.num_cameras(); ++c) {
    CommitFolder(temp_folders[c].string(), (fs::path(out_folder) / episode.rig.cameras[c].name / "mask").string());
    const RigCamera& camera = episode.rig.cameras[c];
    summary->foreground_fraction.push_back(static_cast<double>(foreground_pixels[c]) /
                                           (static_cast<double>(camera.intrinsics.width) * camera.intrinsics.height *
                                            episode.num_frames()));
  }
  WriteMasksFile(masks_file, (fs::path(out_folder) / "masks.yaml").string());
  fs::remove(incomplete);
}

}  // namespace

SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, KnownBodies* known,
                          const std::string& out_folder, Progress* progress) {
  options.Check();
  // Library code never prints: PCL's registration and segmentation report to the console ("Not enough
  // correspondences") for outcomes this stage counts itself.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  const int num_cameras = episode.num_cameras(), frames = episode.num_frames();
  const fs::path incomplete = fs::path(out_folder) / ".p4d_segment_incomplete";
  StaticScene scene;
  scene.use_octomap = PrepareOutput(episode, options, out_folder, incomplete);
  const bool need_octomap = std::find(scene.use_octomap.begin(), scene.use_octomap.end(), true) != scene.use_octomap.end();
  const int model_frames = std::min(frames, options.max_model_frames);
  SegmentSummary summary;
  summary.frames = frames;
  summary.model_frames = model_frames;
  int64_t model_steps = 0;
  for (int c = 0; c < num_cameras; ++c) model_steps += episode.rig.cameras[c].is_moving() ? 0 : model_frames;
  if (need_octomap && options.octomap_freed) model_steps += frames;
  ProgressStart(progress, "segment", model_steps + frames);

  std::vector<RayTable> rays;
  for (const RigCamera& camera : episode.rig.cameras) rays.push_back(RayTable::Compute(camera.intrinsics));
  BuildStaticScene(episode, options, rays, model_frames, &scene, &summary, progress);

  // ---- per frame: foreground, known bodies, instances ----
  std::vector<std::string> body_names = known != nullptr ? known->BodyNames() : std::vector<std::string>{};
  const int num_bodies = static_cast<int>(body_names.size());
  std::map<int, SegmentValue> values;  // by value
  for (int b = 0; b < num_bodies; ++b) {
    SegmentValue& value = values[1 + b];
    value.value = 1 + b;
    value.label = "robot";
    value.body = body_names[b];
    value.first_frame = -1;
  }
  InstanceLabeller instances(1 + num_bodies);
  std::vector<fs::path> temp_folders;
  for (const RigCamera& camera : episode.rig.cameras) {
    temp_folders.push_back(fs::path(out_folder) / camera.name / "mask.tmp");
    fs::remove_all(temp_folders.back());
    CreateOutputFolders(temp_folders.back().string());  // removed if the run fails
    summary.cameras.push_back(camera.name);
  }
  for (int c = 0; c < num_cameras; ++c) {
    summary.foreground_method.push_back(scene.use_octomap[c]            ? "octomap"
                                        : scene.moving[c] != nullptr ? "moving depth"
                                                                     : "depth");
    int64_t with_background = 0;
    for (double z : scene.background_m[c]) with_background += z > 0;
    summary.background_valid_fraction.push_back(
        scene.background_m[c].empty() ? 0 : static_cast<double>(with_background) / scene.background_m[c].size());
  }
  std::vector<int64_t> foreground_pixels(num_cameras, 0);
  std::map<int, std::set<int>> frames_seen;  // per value, the frames it appears in
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * options.opening_px + 1, 2 * options.opening_px + 1));
  for (int f = 0; f < frames; ++f) {
    std::vector<LabelImage> masks(num_cameras);
    std::vector<DepthImage> depths(num_cameras);
    std::vector<cv::Mat> foreground(num_cameras);
    for (int c = 0; c < num_cameras; ++c) {
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      depths[c] = LoadFrameDepth(episode, c, f);
      foreground[c] = Foreground(episode, options, scene, rays[c], c, f, depths[c], kernel);
      masks[c].width = k.width;
      masks[c].height = k.height;
      masks[c].data.assign(static_cast<size_t>(k.width) * k.height, 0);
    }
    // Known bodies first: any pixel on their surface, foreground or not (a robot base never moves).
    if (known != nullptr) LabelKnownBodies(episode, rays, f, options, known, depths, &masks);
    if (!options.instances) {
      // One value for the rest of the foreground, after the known bodies' values.
      for (int c = 0; c < num_cameras; ++c) {
        for (size_t i = 0; i < masks[c].data.size(); ++i) {
          if (masks[c].data[i] == 0 && foreground[c].data[i]) masks[c].data[i] = static_cast<uint16_t>(1 + num_bodies);
        }
      }
    } else {
      LabelInstances(episode, options, scene, rays, f, depths, foreground, &instances, &values, &masks, &summary);
    }
    for (int c = 0; c < num_cameras; ++c) FillDepthHoles(depths[c], &masks[c]);
    CountAndSave(episode, f, masks, temp_folders, &values, &foreground_pixels, &frames_seen);
    ProgressAdvance(progress);
  }
  instances.Finish(options, &values);
  if (options.instances) DropShortInstances(episode, options, temp_folders, &values, &foreground_pixels, &summary);
  WriteOutput(episode, options, values, temp_folders, foreground_pixels, out_folder, incomplete, &summary);
  ProgressFinish(progress);
  return summary;
}

}  // namespace p4d
