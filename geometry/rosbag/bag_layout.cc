// The cameras of the common RGB-D bag layouts and the pairing of their images into frames (bag_layout.h).
#include <algorithm>
#include <cstdlib>
#include <map>
#include <regex>
#include <set>

#include "core/error.h"
#include "geometry/rosbag/bag_layout.h"

namespace p4d {
namespace {

constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kInfo = "sensor_msgs/CameraInfo";

// The first of `candidates` (raw before its transports) the bag has with an image type, or "".
std::string FirstImageTopic(const std::vector<BagTopic>& topics, const std::vector<std::string>& candidates) {
  for (const std::string& topic : candidates) {
    const std::string type = TopicType(topics, topic);
    if (type == kImage || type == kCompressed) return topic;
  }
  return "";
}

// A camera name from a topic namespace: its last part ("/cam_1" -> "cam_1"), "camera" when empty.
std::string NameOf(const std::string& ns) {
  const size_t slash = ns.find_last_of('/');
  std::string name = slash == std::string::npos ? ns : ns.substr(slash + 1);
  if (name.empty() || name[0] == '.') name = "camera" + name;
  return name;
}

std::vector<BagCameraTopics> RealsenseRos(const std::vector<BagTopic>& topics) {
  static const std::regex colour("^(.*)/color/(image_raw|image_rect_color)(/compressed)?$");
  std::set<std::string> namespaces;
  std::smatch match;
  for (const BagTopic& t : topics) {
    if (std::regex_match(t.topic, match, colour)) namespaces.insert(match[1].str());
  }
  std::vector<BagCameraTopics> cameras;
  for (const std::string& ns : namespaces) {
    BagCameraTopics camera;
    camera.name = NameOf(ns);
    camera.color_topic =
        FirstImageTopic(topics, {ns + "/color/image_raw", ns + "/color/image_rect_color",
                                 ns + "/color/image_raw/compressed", ns + "/color/image_rect_color/compressed"});
    camera.color_info_topic = ns + "/color/camera_info";
    camera.depth_topic = FirstImageTopic(
        topics, {ns + "/aligned_depth_to_color/image_raw", ns + "/aligned_depth_to_color/image_raw/compressedDepth"});
    if (!camera.depth_topic.empty()) {
      camera.depth_aligned = true;
      camera.depth_info_topic = ns + "/aligned_depth_to_color/camera_info";
    } else {
      camera.depth_topic =
          FirstImageTopic(topics, {ns + "/depth/image_rect_raw", ns + "/depth/image_rect_raw/compressedDepth"});
      camera.depth_info_topic = ns + "/depth/camera_info";
    }
    if (camera.color_topic.empty() || camera.depth_topic.empty()) continue;
    cameras.push_back(camera);
  }
  return cameras;
}

std::vector<BagCameraTopics> RealsenseViewer(const std::vector<BagTopic>& topics) {
  static const std::regex stream("^(/device_([0-9]+))/(sensor_[0-9]+)/(Color|Depth)_0/image/data$");
  std::map<std::string, BagCameraTopics> devices;
  std::smatch match;
  for (const BagTopic& t : topics) {
    if (!std::regex_match(t.topic, match, stream) || t.datatype != kImage) continue;
    BagCameraTopics& camera = devices[match[1].str()];
    camera.name = "device_" + match[2].str();
    const std::string prefix = match[1].str() + "/" + match[3].str() + "/" + match[4].str() + "_0";
    if (match[4] == "Color") {
      camera.color_topic = t.topic;
      camera.color_info_topic = prefix + "/info/camera_info";
      camera.color_extrinsics_topic = prefix + "/tf/0";
    } else {
      camera.depth_topic = t.topic;
      camera.depth_info_topic = prefix + "/info/camera_info";
      camera.depth_extrinsics_topic = prefix + "/tf/0";
      // Older writers name the option "Depth Units", newer ones "Depth_Units".
      const std::string option = match[1].str() + "/" + match[3].str() + "/option/";
      camera.depth_units_topic = TopicType(topics, option + "Depth_Units/value").empty() ? option + "Depth Units/value"
                                                                                         : option + "Depth_Units/value";
    }
  }
  std::vector<BagCameraTopics> cameras;
  for (const auto& [device, camera] : devices) {
    if (!camera.color_topic.empty() && !camera.depth_topic.empty()) cameras.push_back(camera);
  }
  return cameras;
}

// "/a/b/image_raw/compressed" -> "/a/b/camera_info".
std::string SiblingInfo(const std::string& image_topic) {
  std::string base = image_topic;
  for (const char* transport : {"/compressedDepth", "/compressed"}) {
    const std::string suffix(transport);
    if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0) {
      base.resize(base.size() - suffix.size());
      break;
    }
  }
  const size_t slash = base.find_last_of('/');
  return (slash == std::string::npos ? std::string() : base.substr(0, slash)) + "/camera_info";
}

}  // namespace

std::string TopicType(const std::vector<BagTopic>& topics, const std::string& topic) {
  for (const BagTopic& t : topics) {
    if (t.topic == topic) return t.datatype;
  }
  return "";
}

std::vector<BagCameraTopics> DetectBagCameras(const std::vector<BagTopic>& topics, std::string* layout) {
  std::vector<BagCameraTopics> cameras = RealsenseRos(topics);
  *layout = cameras.empty() ? "" : "realsense-ros";
  if (cameras.empty()) {
    cameras = RealsenseViewer(topics);
    if (!cameras.empty()) *layout = "realsense-viewer";
  }
  std::set<std::string> names;
  for (BagCameraTopics& camera : cameras) {  // unique names: "camera", "camera_2", ...
    std::string name = camera.name;
    for (int k = 2; names.count(name); ++k) name = camera.name + "_" + std::to_string(k);
    camera.name = name;
    names.insert(name);
  }
  return cameras;
}

BagCameraTopics ParseTopicsSpec(const std::string& spec) {
  const std::string expected = "NAME=COLOR_TOPIC,DEPTH_TOPIC[,COLOR_INFO_TOPIC[,DEPTH_INFO_TOPIC]]";
  const size_t eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--topics", "value", expected, "'" + spec + "'");
  std::vector<std::string> parts;
  size_t start = eq + 1;
  while (true) {
    const size_t comma = spec.find(',', start);
    parts.push_back(spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (parts.size() < 2 || parts.size() > 4 ||
      std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty() || p[0] != '/'; })) {
    throw InputError("--topics", "value", expected + " with topics starting with '/'", "'" + spec + "'");
  }
  BagCameraTopics camera;
  camera.name = spec.substr(0, eq);
  if (camera.name.find_first_of("/\\") != std::string::npos || camera.name[0] == '.') {
    throw InputError("--topics", "NAME", "a folder name (no '/', not starting with '.')", "'" + camera.name + "'");
  }
  camera.color_topic = parts[0];
  camera.depth_topic = parts[1];
  camera.color_info_topic = parts.size() > 2 ? parts[2] : SiblingInfo(parts[0]);
  camera.depth_info_topic = parts.size() > 3 ? parts[3] : SiblingInfo(parts[1]);
  return camera;
}

std::vector<BagCameraTopics> ChooseBagCameras(const std::vector<BagTopic>& topics,
                                              const std::vector<BagCameraTopics>& given, const std::string& recording,
                                              const std::function<std::string(const std::string&)>& file_of,
                                              std::string* layout) {
  std::vector<BagCameraTopics> cameras = given;
  *layout = "--topics";
  if (cameras.empty()) {
    cameras = DetectBagCameras(topics, layout);
    if (cameras.empty()) {
      throw InputError(recording, "topics",
                       "the realsense-ros or RealSense Viewer topics of a colour and a depth camera (or --topics)",
                       std::to_string(topics.size()) + " topics, none of them such");
    }
  }
  for (const BagCameraTopics& c : cameras) {
    for (const std::string* topic : {&c.color_topic, &c.depth_topic}) {
      const std::string type = TopicType(topics, *topic);
      if (type != kImage && type != kCompressed) {
        throw InputError(file_of(*topic), *topic, "a topic of sensor_msgs/Image or CompressedImage",
                         type.empty() ? "no such topic in the bags" : "a topic of " + type);
      }
    }
  }
  return cameras;
}

int64_t NearestStamp(const std::vector<int64_t>& sorted, int64_t ns, int64_t tolerance_ns) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), ns);
  int64_t best = -1, best_gap = tolerance_ns + 1;
  for (auto candidate : {it, it == sorted.begin() ? sorted.end() : it - 1}) {
    if (candidate == sorted.end()) continue;
    const int64_t gap = std::abs(*candidate - ns);
    if (gap < best_gap) best_gap = gap, best = candidate - sorted.begin();
  }
  return best;
}

PairedFrames PairFrames(const std::vector<CameraStamps>& cameras, int64_t tolerance_ns, int64_t max_frames) {
  constexpr double kNsPerMs = 1e6;
  const size_t num_cameras = cameras.size();
  PairedFrames frames;
  frames.color_ns.resize(num_cameras);
  frames.depth_ns.resize(num_cameras);
  frames.max_sync_offset_ms.assign(num_cameras, 0.0);
  std::vector<std::set<int64_t>> used_color(num_cameras), used_depth(num_cameras);
  for (int64_t reference : cameras[0].color_ns) {
    if (max_frames > 0 && static_cast<int64_t>(frames.reference_ns.size()) >= max_frames) break;
    std::vector<int64_t> colour(num_cameras), depth(num_cameras);  // indices into the camera's stamps
    bool complete = true;
    for (size_t c = 0; c < num_cameras && complete; ++c) {
      const CameraStamps& cs = cameras[c];
      const int64_t ci = NearestStamp(cs.color_ns, reference, tolerance_ns);
      const int64_t di = ci < 0 ? -1 : NearestStamp(cs.depth_ns, cs.color_ns[ci], tolerance_ns);
      complete = ci >= 0 && di >= 0 && !used_color[c].count(ci) && !used_depth[c].count(di);
      if (!complete) break;
      colour[c] = ci;
      depth[c] = di;
      frames.max_sync_offset_ms[c] =
          std::max({frames.max_sync_offset_ms[c], std::abs(cs.color_ns[ci] - cs.depth_ns[di]) / kNsPerMs,
                    std::abs(cs.color_ns[ci] - reference) / kNsPerMs});
    }
    if (!complete) {
      ++frames.reference_frames_dropped;
      continue;
    }
    for (size_t c = 0; c < num_cameras; ++c) {
      used_color[c].insert(colour[c]);
      used_depth[c].insert(depth[c]);
      frames.color_ns[c].push_back(cameras[c].color_ns[colour[c]]);
      frames.depth_ns[c].push_back(cameras[c].depth_ns[depth[c]]);
    }
    frames.reference_ns.push_back(reference);
  }
  return frames;
}

}  // namespace p4d
