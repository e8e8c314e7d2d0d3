#include "geometry/rosbag2/cdr.h"

#include <algorithm>
#include <cstring>

#include "core/error.h"

namespace p4d::rosbag2 {
namespace {

// The encapsulation header: representation id (2 bytes, big-endian) and options (2 bytes).
constexpr size_t kEncapsulationBytes = 4;
constexpr uint8_t kCdrBigEndian = 0x00, kCdrLittleEndian = 0x01;  // the second byte; the first is 0 for both
constexpr int64_t kNsPerS = 1000000000;

bool HostIsLittleEndian() {
  const uint16_t one = 1;
  uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

void Swap(uint8_t* bytes, size_t size) { std::reverse(bytes, bytes + size); }

}  // namespace

CdrReader::CdrReader(const uint8_t* data, size_t size, const std::string& where) : where_(where) {
  if (size < kEncapsulationBytes) {
    throw InputError(where, "CDR encapsulation header", "4 bytes", std::to_string(size) + " bytes (an empty message)");
  }
  if (data[0] != 0 || (data[1] != kCdrBigEndian && data[1] != kCdrLittleEndian)) {
    char found[32];
    std::snprintf(found, sizeof(found), "0x%02x%02x", data[0], data[1]);
    throw InputError(where, "CDR encapsulation", "plain CDR (0x0000 big-endian or 0x0001 little-endian)",
                     std::string(found) + " (PL_CDR or XCDR2 are not read)");
  }
  big_endian_ = data[1] == kCdrBigEndian;
  body_ = data + kEncapsulationBytes;
  size_ = size - kEncapsulationBytes;
}

const uint8_t* CdrReader::Take(size_t bytes, size_t alignment, const char* field) {
  const size_t start = (offset_ + alignment - 1) / alignment * alignment;
  if (start > size_ || bytes > size_ - start) {
    throw InputError(where_, std::string("field '") + field + "'",
                     std::to_string(bytes) + " bytes at byte " + std::to_string(start + kEncapsulationBytes),
                     "a message of " + std::to_string(size_ + kEncapsulationBytes) + " bytes (cut short)");
  }
  offset_ = start + bytes;
  return body_ + start;
}

template <typename T>
T CdrReader::Primitive(const char* field) {
  uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, Take(sizeof(T), sizeof(T), field), sizeof(T));
  if (big_endian_ == HostIsLittleEndian()) Swap(bytes, sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

uint8_t CdrReader::U8(const char* field) { return *Take(1, 1, field); }
uint32_t CdrReader::U32(const char* field) { return Primitive<uint32_t>(field); }
int32_t CdrReader::I32(const char* field) { return Primitive<int32_t>(field); }
float CdrReader::F32(const char* field) { return Primitive<float>(field); }
double CdrReader::F64(const char* field) { return Primitive<double>(field); }

uint32_t CdrReader::Count(const char* field, size_t element_bytes) {
  const uint32_t count = U32(field);
  if (element_bytes > 0 && count > (size_ - offset_) / element_bytes) {
    throw InputError(where_, std::string("field '") + field + "'",
                     "at most " + std::to_string((size_ - offset_) / element_bytes) + " elements (what is left)",
                     "a count of " + std::to_string(count));
  }
  return count;
}

std::string CdrReader::String(const char* field) {
  const uint32_t length = Count(field, 1);  // counts the terminating NUL; 0 from some writers for ""
  const uint8_t* bytes = Take(length, 1, field);
  size_t chars = length;
  if (chars > 0 && bytes[chars - 1] == 0) --chars;
  return std::string(reinterpret_cast<const char*>(bytes), chars);
}

std::vector<uint8_t> CdrReader::Bytes(const char* field) {
  const uint32_t count = Count(field, 1);
  const uint8_t* bytes = Take(count, 1, field);
  return std::vector<uint8_t>(bytes, bytes + count);
}

std::vector<double> CdrReader::F64s(const char* field) {
  const uint32_t count = Count(field, sizeof(double));
  std::vector<double> values(count);
  for (double& v : values) v = F64(field);
  return values;
}

std::vector<std::string> CdrReader::Strings(const char* field) {
  const uint32_t count = Count(field, sizeof(uint32_t));  // each string holds at least its length
  std::vector<std::string> values(count);
  for (std::string& v : values) v = String(field);
  return values;
}

rosmsg::Header CdrReader::Header() {
  rosmsg::Header header;
  const int32_t sec = I32("header.stamp.sec");
  const uint32_t nanosec = U32("header.stamp.nanosec");
  header.stamp_ns = int64_t{sec} * kNsPerS + nanosec;
  header.frame_id = String("header.frame_id");
  return header;
}

rosmsg::Image DecodeImage(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  rosmsg::Image image;
  image.header = r.Header();
  image.height = r.U32("height");
  image.width = r.U32("width");
  image.encoding = r.String("encoding");
  image.is_bigendian = r.U8("is_bigendian") != 0;
  image.step = r.U32("step");
  image.data = r.Bytes("data");
  return image;
}

rosmsg::CompressedImage DecodeCompressedImage(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  rosmsg::CompressedImage image;
  image.header = r.Header();
  image.format = r.String("format");
  image.data = r.Bytes("data");
  return image;
}

rosmsg::CameraInfo DecodeCameraInfo(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  rosmsg::CameraInfo info;
  info.header = r.Header();
  info.height = r.U32("height");
  info.width = r.U32("width");
  info.distortion_model = r.String("distortion_model");
  info.d = r.F64s("d");
  for (double& k : info.k) k = r.F64("k");
  // r[9], p[12], binning, roi follow: not used, but a message cut short before them is refused.
  constexpr int kRectificationAndProjection = 9 + 12;
  for (int i = 0; i < kRectificationAndProjection; ++i) r.F64("r, p");
  return info;
}

static rosmsg::Transform DecodeTransformFields(CdrReader* r) {
  rosmsg::Transform t;
  for (double& v : t.translation) v = r->F64("transform.translation");
  for (double& v : t.rotation_xyzw) v = r->F64("transform.rotation");
  return t;
}

rosmsg::TfMessage DecodeTfMessage(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  rosmsg::TfMessage tf;
  // A TransformStamped holds at least its header's stamp and two string lengths.
  constexpr size_t kMinTransformBytes = 16;
  tf.transforms.resize(r.Count("transforms", kMinTransformBytes));
  for (rosmsg::TransformStamped& t : tf.transforms) {
    t.header = r.Header();
    t.child_frame_id = r.String("child_frame_id");
    t.transform = DecodeTransformFields(&r);
  }
  return tf;
}

rosmsg::JointState DecodeJointState(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  rosmsg::JointState joints;
  joints.header = r.Header();
  joints.name = r.Strings("name");
  joints.position = r.F64s("position");
  joints.velocity = r.F64s("velocity");
  joints.effort = r.F64s("effort");
  return joints;
}

rosmsg::Transform DecodeTransform(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  return DecodeTransformFields(&r);
}

float DecodeFloat32(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  return r.F32("data");
}

int64_t DecodeHeaderStamp(const uint8_t* data, size_t size, const std::string& where) {
  CdrReader r(data, size, where);
  const int32_t sec = r.I32("header.stamp.sec");
  return int64_t{sec} * kNsPerS + r.U32("header.stamp.nanosec");
}

CdrWriter::CdrWriter(bool big_endian) : big_endian_(big_endian) {
  bytes_ = std::string{0, static_cast<char>(big_endian ? kCdrBigEndian : kCdrLittleEndian), 0, 0};
}

void CdrWriter::Put(const void* value, size_t size) {
  while ((bytes_.size() - kEncapsulationBytes) % size != 0) bytes_.push_back(0);
  uint8_t bytes[8];
  std::memcpy(bytes, value, size);
  if (big_endian_ == HostIsLittleEndian()) Swap(bytes, size);
  bytes_.append(reinterpret_cast<const char*>(bytes), size);
}

void CdrWriter::U8(uint8_t value) { Put(&value, 1); }
void CdrWriter::U32(uint32_t value) { Put(&value, 4); }
void CdrWriter::I32(int32_t value) { Put(&value, 4); }
void CdrWriter::F64(double value) { Put(&value, 8); }
void CdrWriter::String(const std::string& value) {
  U32(static_cast<uint32_t>(value.size() + 1));
  bytes_.append(value);
  bytes_.push_back(0);
}
void CdrWriter::Bytes(const std::vector<uint8_t>& value) {
  U32(static_cast<uint32_t>(value.size()));
  bytes_.append(reinterpret_cast<const char*>(value.data()), value.size());
}
void CdrWriter::F64s(const std::vector<double>& value) {
  U32(static_cast<uint32_t>(value.size()));
  for (double v : value) F64(v);
}
void CdrWriter::Header(const rosmsg::Header& header) {
  I32(static_cast<int32_t>(header.stamp_ns / kNsPerS));
  U32(static_cast<uint32_t>(header.stamp_ns % kNsPerS));
  String(header.frame_id);
}

std::string EncodeImage(const rosmsg::Image& image, bool big_endian) {
  CdrWriter w(big_endian);
  w.Header(image.header);
  w.U32(image.height);
  w.U32(image.width);
  w.String(image.encoding);
  w.U8(image.is_bigendian ? 1 : 0);
  w.U32(image.step);
  w.Bytes(image.data);
  return w.bytes();
}

std::string EncodeCameraInfo(const rosmsg::CameraInfo& info, bool big_endian) {
  CdrWriter w(big_endian);
  w.Header(info.header);
  w.U32(info.height);
  w.U32(info.width);
  w.String(info.distortion_model);
  w.F64s(info.d);
  for (double k : info.k) w.F64(k);
  const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (double v : r) w.F64(v);
  const double p[12] = {info.k[0], 0, info.k[2], 0, 0, info.k[4], info.k[5], 0, 0, 0, 1, 0};
  for (double v : p) w.F64(v);
  for (int i = 0; i < 2; ++i) w.U32(0);  // binning_x, binning_y
  for (int i = 0; i < 4; ++i) w.U32(0);  // roi x_offset, y_offset, height, width
  w.U8(0);                               // roi do_rectify
  return w.bytes();
}

const char* const kImageDefinition =
    "std_msgs/Header header\n"
    "uint32 height\n"
    "uint32 width\n"
    "string encoding\n"
    "uint8 is_bigendian\n"
    "uint32 step\n"
    "uint8[] data\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n";

const char* const kCameraInfoDefinition =
    "std_msgs/Header header\n"
    "uint32 height\n"
    "uint32 width\n"
    "string distortion_model\n"
    "float64[] d\n"
    "float64[9] k\n"
    "float64[9] r\n"
    "float64[12] p\n"
    "uint32 binning_x\n"
    "uint32 binning_y\n"
    "RegionOfInterest roi\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n"
    "================================================================================\n"
    "MSG: sensor_msgs/RegionOfInterest\n"
    "uint32 x_offset\n"
    "uint32 y_offset\n"
    "uint32 height\n"
    "uint32 width\n"
    "bool do_rectify\n";

}  // namespace p4d::rosbag2
