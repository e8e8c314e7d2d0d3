// A coloured, optionally labelled point cloud in the world frame.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace p4d {

struct PointCloud {
  std::vector<Eigen::Vector3f> points_in_world;  // metres, world frame
  std::vector<std::array<uint8_t, 3>> colors;    // R G B, one per point
  std::vector<uint16_t> labels;                  // one per point, or empty when the cloud has no labels

  size_t size() const { return points_in_world.size(); }
  bool has_labels() const { return !labels.empty(); }
};

}  // namespace p4d
