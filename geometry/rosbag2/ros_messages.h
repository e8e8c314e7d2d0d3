// The fields of the ROS messages P4D reads, as plain structs: what a ROS 1 bag (geometry/rosbag/) and a ROS 2
// recording (cdr.h) decode to, so that everything after the message level (layouts, pairing, registration, poses,
// resume) is one code path. Stamps are nanoseconds since the epoch whatever the ROS version stored.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace p4d::rosmsg {

// std_msgs/Header (ROS 1's seq is not kept).
struct Header {
  int64_t stamp_ns = 0;
  std::string frame_id;
};

// sensor_msgs/Image.
struct Image {
  Header header;
  uint32_t height = 0, width = 0;
  std::string encoding;
  bool is_bigendian = false;
  uint32_t step = 0;  // bytes per row
  std::vector<uint8_t> data;
};

// sensor_msgs/CompressedImage.
struct CompressedImage {
  Header header;
  std::string format;
  std::vector<uint8_t> data;
};

// sensor_msgs/CameraInfo: the fields P4D uses (ROS 1's D and K, ROS 2's d and k).
struct CameraInfo {
  Header header;
  uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};  // row-major 3x3 camera matrix
};

// geometry_msgs/Transform: parent_from_child.
struct Transform {
  std::array<double, 3> translation{};
  std::array<double, 4> rotation_xyzw{0, 0, 0, 1};
};

// geometry_msgs/TransformStamped.
struct TransformStamped {
  Header header;  // frame_id: the parent frame
  std::string child_frame_id;
  Transform transform;
};

// tf2_msgs/TFMessage.
struct TfMessage {
  std::vector<TransformStamped> transforms;
};

// sensor_msgs/JointState.
struct JointState {
  Header header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};

}  // namespace p4d::rosmsg
