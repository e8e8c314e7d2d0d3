// Decoding of the image messages of RGB-D bags into P4D images, and depth registration (internal to p4d_rosbag;
// no ROS types: the importer hands over the messages' fields, so that these are tested without bags).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/camera.h"
#include "geometry/image.h"

namespace p4d::rosbag_internal {

// A sensor_msgs/Image's fields.
struct RawImage {
  int width = 0, height = 0;
  std::string encoding;
  bool big_endian = false;
  int64_t step = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

// The encoding of a camera's first image (an Image's encoding, a CompressedImage's format) is one the decoders
// below read: InputError naming `where` otherwise, before anything is written.
void CheckColourEncoding(const std::string& encoding, bool compressed, const std::string& where);
void CheckDepthEncoding(const std::string& encoding, bool compressed, const std::string& where);

// Colour from an Image (rgb8, bgr8, rgba8, bgra8, mono8). InputError naming `where` (bag: topic) otherwise.
ColorImage DecodeColor(const RawImage& image, const std::string& where);

// Depth in metres per pixel (0 = none) from an Image: 16UC1 / mono16 times `unit_m`, or 32FC1 (metres).
std::vector<float> DecodeDepthM(const RawImage& image, double unit_m, const std::string& where);

// Depth in metres per pixel from a CompressedImage of the compressedDepth transport ("16UC1; compressedDepth png"
// or "32FC1; compressedDepth png": a 12-byte header, then a PNG of the values or of quantised inverse depth).
std::vector<float> DecodeCompressedDepthM(const std::string& format, const uint8_t* data, size_t size, double unit_m,
                                          int* width, int* height, const std::string& where);

// The PNG of a compressedDepth message (the bytes after its 12-byte header) where it holds the depth values
// themselves ("16UC1; compressedDepth png", "mono16; ..."): what an import writes as it arrived. Empty for 32FC1
// (quantised inverse depth, not the written values) and for a message too short to hold a PNG.
std::string CompressedDepthValuesPng(const std::string& format, const uint8_t* data, size_t size);

// Metres to 16-bit units of `scale_m` (rounded; beyond 65535 units -> 0, counted in *out_of_range).
DepthImage QuantiseDepth(const std::vector<float>& depth_m, int width, int height, double scale_m,
                         int64_t* out_of_range);

// Depth of the depth camera re-projected into the colour camera: each depth pixel's point moved by
// colour_from_depth and splatted (nearest point wins) over the colour pixels its footprint covers.
std::vector<float> RegisterDepth(const std::vector<float>& depth_m, const CameraIntrinsics& depth_camera,
                                 const CameraIntrinsics& colour_camera, const Eigen::Isometry3d& colour_from_depth);

}  // namespace p4d::rosbag_internal
