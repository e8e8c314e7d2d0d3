// ROS 2 messages in CDR (OMG XCDR1, the serialisation of rmw_fastrtps / cyclonedds / rosbag2): a 4-byte
// encapsulation header (0x00 0x00 big-endian, 0x00 0x01 little-endian, then 2 option bytes), then the fields in
// order, each primitive aligned to its own size (at most 8) counted from the byte after the header; strings as a
// uint32 length that counts the terminating NUL, then the bytes and the NUL; sequences as a uint32 count, then the
// elements; fixed arrays without a count. Decoding of the message types P4D reads into ros_messages.h, and the
// writer the tests and `p4d bench import` write recordings with.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/rosbag2/ros_messages.h"

namespace p4d::rosbag2 {

// Reads one CDR message; InputError naming `where` (FILE: TOPIC) and the field for a message cut short, another
// encapsulation (PL_CDR, XCDR2) or a length beyond the message.
class CdrReader {
 public:
  CdrReader(const uint8_t* data, size_t size, const std::string& where);

  bool big_endian() const { return big_endian_; }
  uint8_t U8(const char* field);
  uint32_t U32(const char* field);
  int32_t I32(const char* field);
  float F32(const char* field);
  double F64(const char* field);
  std::string String(const char* field);
  std::vector<uint8_t> Bytes(const char* field);  // sequence<uint8>
  std::vector<double> F64s(const char* field);    // sequence<float64>
  std::vector<std::string> Strings(const char* field);
  uint32_t Count(const char* field, size_t element_bytes);  // a sequence's count, checked against what is left
  rosmsg::Header Header();

 private:
  const uint8_t* Take(size_t bytes, size_t alignment, const char* field);
  template <typename T>
  T Primitive(const char* field);

  const uint8_t* body_;  // after the encapsulation header
  size_t size_;          // bytes after the header
  size_t offset_ = 0;
  bool big_endian_ = false;
  std::string where_;
};

// The message types, by their ROS 2 names without "/msg/" ("sensor_msgs/Image"). `where` names file and topic.
rosmsg::Image DecodeImage(const uint8_t* data, size_t size, const std::string& where);
rosmsg::CompressedImage DecodeCompressedImage(const uint8_t* data, size_t size, const std::string& where);
rosmsg::CameraInfo DecodeCameraInfo(const uint8_t* data, size_t size, const std::string& where);
rosmsg::TfMessage DecodeTfMessage(const uint8_t* data, size_t size, const std::string& where);
rosmsg::JointState DecodeJointState(const uint8_t* data, size_t size, const std::string& where);
rosmsg::Transform DecodeTransform(const uint8_t* data, size_t size, const std::string& where);
float DecodeFloat32(const uint8_t* data, size_t size, const std::string& where);
// The header stamp of a message that starts with a std_msgs/Header (Image, CompressedImage), nanoseconds.
int64_t DecodeHeaderStamp(const uint8_t* data, size_t size, const std::string& where);

// Writes CDR: little-endian unless `big_endian`, alignment as the reader expects.
class CdrWriter {
 public:
  explicit CdrWriter(bool big_endian = false);
  void U8(uint8_t value);
  void U32(uint32_t value);
  void I32(int32_t value);
  void F64(double value);
  void String(const std::string& value);
  void Bytes(const std::vector<uint8_t>& value);
  void F64s(const std::vector<double>& value);
  void Header(const rosmsg::Header& header);
  const std::string& bytes() const { return bytes_; }

 private:
  void Put(const void* value, size_t size);
  std::string bytes_;
  bool big_endian_;
};

std::string EncodeImage(const rosmsg::Image& image, bool big_endian = false);
std::string EncodeCameraInfo(const rosmsg::CameraInfo& info, bool big_endian = false);

// The ros2msg definitions (MCAP schema data) of the types EncodeImage / EncodeCameraInfo write.
extern const char* const kImageDefinition;
extern const char* const kCameraInfoDefinition;

}  // namespace p4d::rosbag2
