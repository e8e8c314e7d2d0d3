#include "export/ply.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <fstream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {
namespace {

static_assert(sizeof(float) == 4, "PLY float is 4 bytes");

template <typename T>
void Put(std::string* out, T value) {
  // x86-64 and aarch64 are little-endian, as is the file format.
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::array<uint8_t, 3> TurboColor(double fraction) {
  static const cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(i) = static_cast<uint8_t>(i);
    cv::Mat colors;
    cv::applyColorMap(ramp, colors, cv::COLORMAP_TURBO);
    return colors;
  }();
  const int index = std::clamp(static_cast<int>(std::lround(fraction * 255.0)), 0, 255);
  const cv::Vec3b bgr = lut.at<cv::Vec3b>(index);
  return {bgr[2], bgr[1], bgr[0]};
}

}  // namespace

void WritePointCloudPly(const PointCloud& cloud, const std::string& path) {
  P4D_CHECK(cloud.colors.size() == cloud.size(), "one colour per point");
  P4D_CHECK(!cloud.has_labels() || cloud.labels.size() == cloud.size(), "one label per point");
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment P4D " << P4D_VERSION << " point cloud, world frame, metres\n"
         << "element vertex " << cloud.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (cloud.has_labels()) header << "property ushort label\n";
  header << "end_header\n";
  std::string out = header.str();
  out.reserve(out.size() + cloud.size() * 17);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points_in_world[i];
    Put(&out, p.x());
    Put(&out, p.y());
    Put(&out, p.z());
    out.append(reinterpret_cast<const char*>(cloud.colors[i].data()), 3);
    if (cloud.has_labels()) Put(&out, cloud.labels[i]);
  }
  WriteFileAtomically(path, out);
}

PointCloud ReadPointCloudPly(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  std::istringstream in(bytes);
  std::string line;
  if (!std::getline(in, line) || line != "ply") throw InputError(path, "header", "'ply' on the first line", "'" + line + "'");
  bool binary = false;
  int64_t vertex_count = -1;
  struct Property {
    std::string type, name;
  };
  std::vector<Property> properties;
  bool in_vertex = false;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "format") {
      std::string format;
      words >> format;
      if (format == "binary_little_endian") binary = true;
      else if (format != "ascii") throw InputError(path, "format", "ascii or binary_little_endian", "'" + format + "'");
    } else if (keyword == "element") {
      std::string name;
      int64_t count;
      words >> name >> count;
      in_vertex = name == "vertex";
      if (in_vertex) vertex_count = count;
      else if (vertex_count < 0) throw InputError(path, "header", "the vertex element first", "'" + name + "'");
    } else if (keyword == "property" && in_vertex) {
      Property property;
      words >> property.type >> property.name;
      if (property.type == "list") throw InputError(path, "vertex property", "scalar properties", "a list");
      properties.push_back(property);
    } else if (keyword == "end_header") {
      break;
    }
  }
  if (vertex_count < 0) throw InputError(path, "header", "an 'element vertex' line", "none");
  auto size_of = [&](const std::string& type) -> int {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32") return 4;
    if (type == "double" || type == "float64") return 8;
    throw InputError(path, "property type", "a PLY scalar type", "'" + type + "'");
  };
  PointCloud cloud;
  bool has_label = false;
  for (const Property& p : properties) has_label = has_label || p.name == "label";
  const size_t data_start = static_cast<size_t>(in.tellg());
  size_t offset = data_start;
  auto read_binary = [&](const std::string& type) -> double {
    const int size = size_of(type);
    if (offset + size > bytes.size()) {
      throw InputError(path, "vertex data", std::to_string(vertex_count) + " vertices", "a truncated file");
    }
    const char* p = bytes.data() + offset;
    offset += size;
    auto get = [&](auto value) { std::memcpy(&value, p, sizeof(value)); return static_cast<double>(value); };
    if (type == "float" || type == "float32") return get(float());
    if (type == "double" || type == "float64") return get(double());
    if (type == "uchar" || type == "uint8") return get(uint8_t());
    if (type == "char" || type == "int8") return get(int8_t());
    if (type == "ushort" || type == "uint16") return get(uint16_t());
    if (type == "short" || type == "int16") return get(int16_t());
    if (type == "uint" || type == "uint32") return get(uint32_t());
    return get(int32_t());
  };
  for (int64_t i = 0; i < vertex_count; ++i) {
    Eigen::Vector3f point = Eigen::Vector3f::Zero();
    std::array<uint8_t, 3> color = {255, 255, 255};
    uint16_t label = 0;
    for (const Property& property : properties) {
      double value;
      if (binary) {
        value = read_binary(property.type);
      } else if (!(in >> value)) {
        throw InputError(path, "vertex data", std::to_string(vertex_count) + " vertices", "a truncated file");
      }
      if (property.name == "x") point.x() = static_cast<float>(value);
      else if (property.name == "y") point.y() = static_cast<float>(value);
      else if (property.name == "z") point.z() = static_cast<float>(value);
      else if (property.name == "red") color[0] = static_cast<uint8_t>(value);
      else if (property.name == "green") color[1] = static_cast<uint8_t>(value);
      else if (property.name == "blue") color[2] = static_cast<uint8_t>(value);
      else if (property.name == "label") label = static_cast<uint16_t>(value);
    }
    cloud.points_in_world.push_back(point);
    cloud.colors.push_back(color);
    if (has_label) cloud.labels.push_back(label);
  }
  return cloud;
}


// The polylines are written as they are produced (two passes over the tracks: vertices, then edges), so memory
// does not grow with episode length beyond the tracks themselves. A track's vertices are consecutive, so an edge
// joins vertex v - 1 and v whenever both of its frames are kept.
TracksPlySummary WriteTracksPly(const Tracks& tracks, const std::string& path, const TracksPlyOptions& options) {
  options.Check();
  tracks.Check(path);
  std::vector<int> frames;
  for (int t = 0; t < tracks.num_frames; t += options.frame_stride) frames.push_back(t);
  auto kept = [&](int t, int n) { return !options.visible_only || tracks.is_visible(t, n); };
  TracksPlySummary summary;
  for (int n = 0; n < tracks.num_points; ++n) {
    bool previous = false;
    for (int t : frames) {
      const bool keep = kept(t, n);
      summary.vertices += keep;
      summary.edges += keep && previous;
      previous = keep;
    }
  }
  if (summary.vertices > std::numeric_limits<int32_t>::max()) {
    throw InputError(path, "vertices", "at most 2^31 - 1 (PLY int indices)",
                     std::to_string(summary.vertices) + "; use a larger frame stride");
  }
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment P4D " << P4D_VERSION
         << " point tracks, world frame, metres; colour = time (turbo ramp)\n"
         << "element vertex " << summary.vertices << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         << "property float time\nproperty int track\n"
         << "element edge " << summary.edges << "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  AtomicFile file(path);
  std::ofstream out(file.temp_path(), std::ios::binary);
  constexpr size_t kFlushBytes = 1 << 20;
  std::string buffer = header.str();
  auto flush = [&](bool always) {
    if (!always && buffer.size() < kFlushBytes) return;
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    buffer.clear();
  };
  const double last = std::max(1, tracks.num_frames - 1);
  for (int n = 0; n < tracks.num_points; ++n) {
    for (int t : frames) {
      if (!kept(t, n)) continue;
      const auto p = tracks.point(t, n);
      Put(&buffer, p.x());
      Put(&buffer, p.y());
      Put(&buffer, p.z());
      const std::array<uint8_t, 3> color = TurboColor(t / last);
      buffer.append(reinterpret_cast<const char*>(color.data()), 3);
      Put(&buffer, static_cast<float>(t));
      Put(&buffer, static_cast<int32_t>(n));
      flush(false);
    }
  }
  int32_t vertex = 0;
  for (int n = 0; n < tracks.num_points; ++n) {
    bool previous = false;
    for (int t : frames) {
      const bool keep = kept(t, n);
      if (keep && previous) {
        Put(&buffer, vertex - 1);
        Put(&buffer, vertex);
        flush(false);
      }
      vertex += keep;
      previous = keep;
    }
  }
  flush(true);
  out.close();
  if (!out) throw InputError(path, "output", "a writable file", "write failure");
  file.Commit();
  return summary;
}

}  // namespace p4d
