#include "geometry/lift/lift.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <pcl/console/print.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"

namespace p4d {

void LiftOptions::Check() const {
  CheckFields(*this, "LiftOptions");
  CheckOption(std::isfinite(min_depth_m), "LiftOptions", "min_depth_m", min_depth_m, "must be finite");
  CheckOption(max_depth_m > min_depth_m, "LiftOptions", "max_depth_m", max_depth_m, "must be > min_depth_m");
  CheckOption(std::isfinite(voxel_size_m), "LiftOptions", "voxel_size_m", voxel_size_m, "must be 0 (off) or > 0");
  for (int i = 0; i < 3; ++i) {
    CheckOption(!(crop_min_m[i] >= crop_max_m[i]) && !std::isnan(crop_min_m[i]) && !std::isnan(crop_max_m[i]),
                "LiftOptions", i == 0 ? "crop_min_m[0]" : i == 1 ? "crop_min_m[1]" : "crop_min_m[2]", crop_min_m[i],
                "must be < crop_max_m");
  }
}

LiftCounts& LiftCounts::operator+=(const LiftCounts& other) {
  pixels += other.pixels;
  no_depth += other.no_depth;
  out_of_range += other.out_of_range;
  no_ray += other.no_ray;
  flying += other.flying;
  cropped += other.cropped;
  lifted += other.lifted;
  return *this;
}

namespace {

// edge[u] = 1 when pixel u of `row` has a 4-neighbour with depth that differs from it by more than `jump` times its
// depth. Neighbours without depth (0) say nothing about an edge; at the image border the pixel itself stands in for
// the missing neighbour. Written as a branch-free loop over the row so that the compiler vectorises it: this
// filter is otherwise the most expensive part of lifting.
void FlagDepthEdges(const uint16_t* up, const uint16_t* row, const uint16_t* down, int width, uint16_t jump_q16,
                    uint8_t* edge) {
  // In 16-bit integers (8 lanes per SSE2 vector): |a - b| > floor(jump * a) equals |a - b| > jump * a for integer
  // depths, and the fixed-point product gives the floor.
  auto jumps = [jump_q16](uint16_t centre, uint16_t neighbour) {
    const uint16_t limit = static_cast<uint16_t>((static_cast<uint32_t>(centre) * jump_q16) >> 16);
    const uint16_t difference = neighbour > centre ? neighbour - centre : centre - neighbour;
    return static_cast<uint8_t>((neighbour != 0) & (difference > limit));
  };
  for (int u = 1; u + 1 < width; ++u) {
    const uint16_t z = row[u];
    edge[u] = jumps(z, row[u - 1]) | jumps(z, row[u + 1]) | jumps(z, up[u]) | jumps(z, down[u]);
  }
  for (int u : {0, width - 1}) {
    const uint16_t z = row[u];
    edge[u] = jumps(z, row[u > 0 ? u - 1 : u]) | jumps(z, row[u + 1 < width ? u + 1 : u]) | jumps(z, up[u]) |
              jumps(z, down[u]);
  }
}

}  // namespace

void LiftDepthImage(const DepthImage& depth, const RayTable& rays, double depth_scale_m,
                    const Eigen::Isometry3d& world_from_camera, const LiftOptions& options, const ColorImage* color,
                    const LabelImage* mask, PointCloud* cloud, LiftCounts* counts) {
  const int width = depth.width, height = depth.height;
  P4D_CHECK(rays.width == width && rays.height == height, "ray table size differs from the depth image");
  P4D_CHECK(color == nullptr || (color->width == width && color->height == height), "colour size differs");
  P4D_CHECK(mask == nullptr || (mask->width == width && mask->height == height), "mask size differs");

  // Work in depth units: the range test and the flying-pixel test are then integer / float comparisons.
  // Depth range as raw units: raw in [min_raw, max_raw] <=> depth in [min_depth_m, max_depth_m].
  const double min_units = std::ceil(options.min_depth_m / depth_scale_m - 1e-9);
  const double max_units = std::floor(options.max_depth_m / depth_scale_m + 1e-9);
  const uint32_t min_raw = static_cast<uint32_t>(std::clamp(min_units, 0.0, 65536.0));
  const uint32_t max_raw = static_cast<uint32_t>(std::min(max_units, 65535.0));  // max_depth_m > 0
  const uint16_t jump_q16 =
      static_cast<uint16_t>(std::min(std::lround(options.flying_pixel_max_jump * 65536.0), 65535L));
  const bool filter_flying = jump_q16 > 0;
  const Eigen::Matrix3f rotation = world_from_camera.linear().cast<float>() * static_cast<float>(depth_scale_m);
  const Eigen::Vector3f translation = world_from_camera.translation().cast<float>();
  const Eigen::Vector3f crop_min(static_cast<float>(std::max(options.crop_min_m[0], -1e30)),
                                 static_cast<float>(std::max(options.crop_min_m[1], -1e30)),
                                 static_cast<float>(std::max(options.crop_min_m[2], -1e30)));
  const Eigen::Vector3f crop_max(static_cast<float>(std::min(options.crop_max_m[0], 1e30)),
                                 static_cast<float>(std::min(options.crop_max_m[1], 1e30)),
                                 static_cast<float>(std::min(options.crop_max_m[2], 1e30)));

  LiftCounts local;
  local.pixels = static_cast<int64_t>(width) * height;
  const bool crop = (crop_min.array() > -1e30f).any() || (crop_max.array() < 1e30f).any();
  // Each row is lifted into small buffers that stay in cache and then appended in one copy: cheaper than
  // push_back's per-point capacity checks, and than sizing the output for the worst case (which writes it twice).
  const size_t base = cloud->size();
  // Room for every pixel, growing geometrically: clouds fused over many frames and cameras are appended to one
  // call at a time, and an exact reserve per call would copy the whole cloud each time.
  const size_t needed = base + static_cast<size_t>(local.pixels);
  auto grow = [needed](auto* vector) {
    if (vector->capacity() < needed) vector->reserve(std::max(needed, 2 * vector->capacity()));
  };
  grow(&cloud->points_in_world);
  grow(&cloud->colors);
  if (mask != nullptr) grow(&cloud->labels);
  std::vector<Eigen::Vector3f> row_points(width);
  std::vector<std::array<uint8_t, 3>> row_colors(width);
  std::vector<uint16_t> row_labels(mask != nullptr ? width : 0);
  Eigen::Vector3f* out_points = row_points.data();
  std::array<uint8_t, 3>* out_colors = row_colors.data();
  uint16_t* out_labels = mask != nullptr ? row_labels.data() : nullptr;
  // Flying-pixel flags of the current row (all zero when the filter is off).
  std::vector<uint8_t> edge(width, 0);
  const uint16_t* data = depth.data.data();
  for (int v = 0; v < height; ++v) {
    const uint16_t* row = data + static_cast<size_t>(v) * width;
    const uint16_t* up = v > 0 ? row - width : row;          // the row itself stands in at the image border:
    const uint16_t* down = v + 1 < height ? row + width : row;  // a pixel never jumps against itself
    const float* ray_row = rays.xy.data() + 2 * static_cast<size_t>(v) * width;
    const uint8_t* color_row = color != nullptr ? color->rgb.data() + 3 * static_cast<size_t>(v) * width : nullptr;
    const uint16_t* mask_row = mask != nullptr ? mask->data.data() + static_cast<size_t>(v) * width : nullptr;
    if (filter_flying) FlagDepthEdges(up, row, down, width, jump_q16, edge.data());
    size_t count = 0;
    for (int u = 0; u < width; ++u) {
      const uint16_t raw = row[u];
      if (raw == 0) {
        ++local.no_depth;
        continue;
      }
      if (raw < min_raw || raw > max_raw) {
        ++local.out_of_range;
        continue;
      }
      if (edge[u]) {
        ++local.flying;
        continue;
      }
      const float z = static_cast<float>(raw);
      const float rx = ray_row[2 * u], ry = ray_row[2 * u + 1];
      if (std::isnan(rx)) {
        ++local.no_ray;
        continue;
      }
      const Eigen::Vector3f point = rotation * Eigen::Vector3f(rx * z, ry * z, z) + translation;
      if (crop && ((point.array() < crop_min.array()).any() || (point.array() > crop_max.array()).any())) {
        ++local.cropped;
        continue;
      }
      out_points[count] = point;
      if (color_row != nullptr) {
        out_colors[count] = {color_row[3 * u], color_row[3 * u + 1], color_row[3 * u + 2]};
      } else {
        out_colors[count] = {255, 255, 255};
      }
      if (out_labels != nullptr) out_labels[count] = mask_row[u];
      ++count;
    }
    cloud->points_in_world.insert(cloud->points_in_world.end(), row_points.begin(), row_points.begin() + count);
    cloud->colors.insert(cloud->colors.end(), row_colors.begin(), row_colors.begin() + count);
    if (mask != nullptr) cloud->labels.insert(cloud->labels.end(), row_labels.begin(), row_labels.begin() + count);
  }
  local.lifted = static_cast<int64_t>(cloud->size() - base);
  if (counts != nullptr) *counts += local;
}

PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_size_m) {
  if (cloud.size() == 0) return cloud;
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr input(new pcl::PointCloud<pcl::PointXYZRGB>);
  input->resize(cloud.size());
  Eigen::Vector3f low = cloud.points_in_world[0], high = low;
  for (size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointXYZRGB& p = (*input)[i];
    p.getVector3fMap() = cloud.points_in_world[i];
    p.r = cloud.colors[i][0];
    p.g = cloud.colors[i][1];
    p.b = cloud.colors[i][2];
    low = low.cwiseMin(cloud.points_in_world[i]);
    high = high.cwiseMax(cloud.points_in_world[i]);
  }
  // PCL indexes voxels with 32-bit integers and silently returns the input when they would overflow.
  const Eigen::Array3d cells = ((high - low).cast<double>().array() / voxel_size_m).floor() + 1;
  if (cells.prod() > static_cast<double>(std::numeric_limits<int32_t>::max())) {
    throw InputError("LiftOptions.voxel_size_m = " + std::to_string(voxel_size_m) +
                     " (too small for a cloud extent of " + std::to_string((high - low).maxCoeff()) +
                     " m: more than 2^31 voxels; use a larger voxel or a crop box)");
  }
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // library code never prints (PCL warns on large grids)
  pcl::VoxelGrid<pcl::PointXYZRGB> grid;
  grid.setInputCloud(input);
  const float leaf = static_cast<float>(voxel_size_m);
  grid.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZRGB> output;
  grid.filter(output);

  PointCloud result;
  result.points_in_world.reserve(output.size());
  result.colors.reserve(output.size());
  for (const pcl::PointXYZRGB& p : output) {
    result.points_in_world.push_back(p.getVector3fMap());
    result.colors.push_back({p.r, p.g, p.b});
  }
  if (cloud.has_labels()) {
    // Majority label per voxel. Each input point's voxel index is recomputed with PCL's own float arithmetic
    // (VoxelGrid::applyFilter); PCL emits one centroid per occupied voxel in ascending index order, so the rank
    // of a point's index among the occupied ones is its output centroid. (PCL's saved leaf layout would do the
    // same with memory proportional to the bounding box: gigabytes for a room at 5 mm.)
    const Eigen::Array3f inverse_leaf = Eigen::Array3f::Constant(1.0f / leaf);
    Eigen::Array3f min_p = cloud.points_in_world[0].array(), max_p = min_p;
    for (const Eigen::Vector3f& p : cloud.points_in_world) {
      min_p = min_p.min(p.array());
      max_p = max_p.max(p.array());
    }
    const Eigen::Array3i min_b = (min_p * inverse_leaf).floor().cast<int>();
    const Eigen::Array3i max_b = (max_p * inverse_leaf).floor().cast<int>();
    const Eigen::Array3i divisions = max_b - min_b + 1;
    std::vector<uint64_t> voxel_of_point(cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Array3i ijk = (cloud.points_in_world[i].array() * inverse_leaf).floor().cast<int>() - min_b;
      voxel_of_point[i] = static_cast<uint64_t>(ijk.x()) +
                          static_cast<uint64_t>(ijk.y()) * divisions.x() +
                          static_cast<uint64_t>(ijk.z()) * divisions.x() * divisions.y();
    }
    std::vector<uint64_t> occupied = voxel_of_point;
    std::sort(occupied.begin(), occupied.end());
    occupied.erase(std::unique(occupied.begin(), occupied.end()), occupied.end());
    P4D_CHECK(occupied.size() == result.size(), "voxel indices differ from PCL's");
    std::vector<std::unordered_map<uint16_t, int>> votes(result.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      const size_t index = std::lower_bound(occupied.begin(), occupied.end(), voxel_of_point[i]) - occupied.begin();
      ++votes[index][cloud.labels[i]];
    }
    result.labels.resize(result.size());
    for (size_t i = 0; i < result.size(); ++i) {
      int best = -1;
      for (const auto& [label, count] : votes[i]) {
        if (count > best || (count == best && label < result.labels[i])) {
          best = count;
          result.labels[i] = label;
        }
      }
    }
  }
  return result;
}

LiftResult RunLift(const LiftInput& input, const LiftOptions& options, Progress* progress) {
  options.Check();
  P4D_CHECK(input.episode != nullptr, "LiftInput.episode is null");
  const Episode& episode = *input.episode;
  std::vector<int> cameras;
  if (options.cameras.empty()) {
    for (int c = 0; c < episode.num_cameras(); ++c) cameras.push_back(c);
  } else {
    for (const std::string& name : options.cameras) {
      int found = -1;
      for (int c = 0; c < episode.num_cameras(); ++c) {
        if (episode.rig.cameras[c].name == name) found = c;
      }
      if (found < 0) throw InputError(episode.path, "camera", "a camera of the rig", "'" + name + "'");
      cameras.push_back(found);
    }
  }
  for (int frame_index : input.frame_indices) {
    if (frame_index < 0 || frame_index >= episode.num_frames()) {
      throw InputError(episode.path, "frame", "a frame index in [0, " + std::to_string(episode.num_frames()) + ")",
                       std::to_string(frame_index));
    }
  }
  bool labelled = options.use_masks;
  for (int c : cameras) labelled = labelled && episode.has_masks(c);

  LiftResult result;
  result.summary.per_camera.resize(cameras.size());
  for (int c : cameras) result.summary.cameras.push_back(episode.rig.cameras[c].name);
  std::vector<RayTable> rays;
  for (int c : cameras) rays.push_back(RayTable::Compute(episode.rig.cameras[c].intrinsics));

  ProgressStart(progress, "lift", static_cast<int64_t>(input.frame_indices.size()));
  for (int frame_index : input.frame_indices) {
    for (size_t i = 0; i < cameras.size(); ++i) {
      const RigCamera& camera = episode.rig.cameras[cameras[i]];
      const RgbdFrame frame = LoadFrame(episode, cameras[i], frame_index);
      LiftDepthImage(frame.depth, rays[i], camera.depth_scale_m, camera.WorldFromCamera(episode.frames[frame_index]),
                     options, &frame.color, labelled ? &frame.mask : nullptr, &result.cloud,
                     &result.summary.per_camera[i]);
    }
    ++result.summary.frames;
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  result.summary.points_before_downsampling = static_cast<int64_t>(result.cloud.size());
  if (options.voxel_size_m > 0) result.cloud = VoxelDownsample(result.cloud, options.voxel_size_m);
  result.summary.points = static_cast<int64_t>(result.cloud.size());
  return result;
}

}  // namespace p4d
