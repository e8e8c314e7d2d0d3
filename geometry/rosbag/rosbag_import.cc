#include "geometry/rosbag/rosbag_import.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include <console_bridge/console.h>
#include <geometry_msgs/Transform.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float32.h>
#include <tf2_msgs/TFMessage.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rig.h"
#include "geometry/rosbag/bag_messages.h"

namespace p4d {
namespace fs = std::filesystem;
using namespace rosbag_internal;

namespace {

constexpr int64_t kNsPerMs = 1000000;
constexpr double kNsPerS = 1e9;
// 16-bit depth of bags without a unit (realsense-ros, REP 118): millimetres.
constexpr double kRosDepthUnitM = 0.001;
// The marker of an import folder: what it was imported from (resumable; another import into it is refused).
constexpr const char* kMarker = ".p4d_import";

// "5", "2.5": a number of an error message, at most 7 significant digits.
std::string FormatNumber(double value) {
  std::ostringstream text;
  text.precision(7);
  text << value;
  return text.str();
}

// "1700000000.033333333 s": a header stamp in error messages.
std::string FormatStamp(int64_t ns) {
  char text[40];
  std::snprintf(text, sizeof(text), "%lld.%09lld s", static_cast<long long>(ns / 1000000000),
                static_cast<long long>(ns % 1000000000));
  return text;
}

int64_t Ns(const ros::Time& t) { return int64_t{t.sec} * 1000000000 + t.nsec; }

// The TF tree of /tf_static: parent of each child frame and parent_from_child.
class TfTree {
 public:
  void Add(const std::string& parent, const std::string& child, const Eigen::Isometry3d& parent_from_child) {
    edges_[child] = {parent, parent_from_child};
  }
  // root_from_frame and the root's name.
  Eigen::Isometry3d RootFromFrame(std::string frame, std::string* root) const {
    Eigen::Isometry3d root_from_frame = Eigen::Isometry3d::Identity();
    for (size_t hops = 0; edges_.count(frame) && hops <= edges_.size(); ++hops) {
      const auto& [parent, parent_from_child] = edges_.at(frame);
      root_from_frame = parent_from_child * root_from_frame;
      frame = parent;
    }
    *root = frame;
    return root_from_frame;
  }
  // a_from_b when both frames are in one tree.
  std::optional<Eigen::Isometry3d> Lookup(const std::string& a, const std::string& b) const {
    if (!a.empty() && a == b) return Eigen::Isometry3d::Identity();
    if (!Knows(a) || !Knows(b)) return std::nullopt;
    std::string root_a, root_b;
    const Eigen::Isometry3d root_from_a = RootFromFrame(a, &root_a), root_from_b = RootFromFrame(b, &root_b);
    if (root_a != root_b) return std::nullopt;
    return root_from_a.inverse() * root_from_b;
  }
  bool Knows(const std::string& frame) const {
    if (edges_.count(frame)) return true;
    for (const auto& [child, edge] : edges_) {
      if (edge.first == frame) return true;
    }
    return false;
  }

 private:
  std::map<std::string, std::pair<std::string, Eigen::Isometry3d>> edges_;
};

Eigen::Isometry3d ToIsometry(const geometry_msgs::Transform& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() =
      Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z).normalized().toRotationMatrix();
  m.translation() = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  return m;
}

// The bags, opened, and their topics.
struct Bags {
  std::vector<std::unique_ptr<rosbag::Bag>> bags;
  std::vector<std::string> paths;
  std::vector<BagTopic> topics;
  std::map<std::string, std::string> bag_of_topic;  // for messages naming the file
};

Bags OpenBags(const std::vector<std::string>& paths) {
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // rosbag_storage logs through it
  Bags bags;
  std::set<std::string> seen;
  for (const std::string& path : paths) {
    if (!fs::is_regular_file(path)) throw InputError(path, "bag", "an existing ROS 1 bag file", "no such file");
    auto bag = std::make_unique<rosbag::Bag>();
    try {
      bag->open(path, rosbag::bagmode::Read);
    } catch (const rosbag::BagUnindexedException&) {
      throw InputError(path, "bag", "an indexed bag", "an unindexed bag (a recording cut short: run rosbag reindex)");
    } catch (const rosbag::BagException& e) {
      throw InputError(path, "bag", "a complete ROS 1 bag (format 2.0)", e.what());
    }
    rosbag::View view(*bag);
    for (const rosbag::ConnectionInfo* connection : view.getConnections()) {
      if (!seen.insert(connection->topic).second) continue;
      bags.topics.push_back({connection->topic, connection->datatype});
      bags.bag_of_topic[connection->topic] = path;
    }
    bags.bags.push_back(std::move(bag));
    bags.paths.push_back(path);
  }
  return bags;
}

std::string BagOf(const Bags& bags, const std::string& topic) {
  auto it = bags.bag_of_topic.find(topic);
  return it != bags.bag_of_topic.end() ? it->second : bags.paths.front();
}

std::string TypeOf(const Bags& bags, const std::string& topic) { return TopicType(bags.topics, topic); }

// A view of `topics` over every bag, in time order.
std::unique_ptr<rosbag::View> ViewOf(const Bags& bags, const std::vector<std::string>& topics) {
  auto view = std::make_unique<rosbag::View>();
  for (const auto& bag : bags.bags) view->addQuery(*bag, rosbag::TopicQuery(topics));
  return view;
}

// Reads a message, turning the bag library's errors (a truncated chunk, a wrong type) into InputErrors.
template <typename Message>
boost::shared_ptr<Message> Instantiate(const rosbag::MessageInstance& m, const Bags& bags) {
  try {
    boost::shared_ptr<Message> message = m.instantiate<Message>();
    if (!message) {
      throw InputError(BagOf(bags, m.getTopic()), m.getTopic(),
                       "messages of type " + std::string(ros::message_traits::DataType<Message>::value()),
                       m.getDataType());
    }
    return message;
  } catch (const rosbag::BagException& e) {
    throw InputError(BagOf(bags, m.getTopic()), m.getTopic(), "readable messages", e.what());
  } catch (const ros::Exception& e) {
    throw InputError(BagOf(bags, m.getTopic()), m.getTopic(), "readable messages", e.what());
  }
}

// What the first pass finds: per camera the image stamps, camera_info, units and transforms; joint states.
struct CameraMeta {
  std::vector<int64_t> color_ns, depth_ns;                      // header stamps, sorted
  std::map<int64_t, ros::Time> color_recorded, depth_recorded;  // header stamp -> the bag's record time
  std::optional<sensor_msgs::CameraInfo> color_info, depth_info;
  std::optional<Eigen::Isometry3d> color_extrinsics, depth_extrinsics;  // Viewer streams' tf/0
  double depth_unit_m = kRosDepthUnitM;
  std::string color_encoding, depth_encoding;
};

struct JointSample {
  int64_t ns = 0;
  std::vector<double> positions;
};

struct Meta {
  std::vector<CameraMeta> cameras;
  TfTree tf;
  std::vector<std::string> joint_names;
  std::vector<JointSample> joints;
  int64_t joint_messages = 0;
};

std::string EncodingOf(const rosbag::MessageInstance& m, const Bags& bags) {
  if (m.getDataType() == "sensor_msgs/CompressedImage")
    return Instantiate<sensor_msgs::CompressedImage>(m, bags)->format;
  return Instantiate<sensor_msgs::Image>(m, bags)->encoding;
}

int64_t StampOf(const rosbag::MessageInstance& m, const Bags& bags) {
  if (m.getDataType() == "sensor_msgs/CompressedImage")
    return Ns(Instantiate<sensor_msgs::CompressedImage>(m, bags)->header.stamp);
  return Ns(Instantiate<sensor_msgs::Image>(m, bags)->header.stamp);
}

Meta ReadMeta(const Bags& bags, const std::vector<BagCameraTopics>& cameras, const RosbagImportOptions& options) {
  Meta meta;
  meta.cameras.resize(cameras.size());
  std::vector<std::string> topics = {"/tf_static"};
  if (!options.joint_states_topic.empty()) topics.push_back(options.joint_states_topic);
  for (const BagCameraTopics& c : cameras) {
    for (const std::string* t : {&c.color_topic, &c.depth_topic, &c.color_info_topic, &c.depth_info_topic,
                                 &c.color_extrinsics_topic, &c.depth_extrinsics_topic, &c.depth_units_topic}) {
      if (!t->empty()) topics.push_back(*t);
    }
  }
  const auto view = ViewOf(bags, topics);
  for (const rosbag::MessageInstance& m : *view) {
    const std::string& topic = m.getTopic();
    if (topic == "/tf_static") {
      const auto message = Instantiate<tf2_msgs::TFMessage>(m, bags);  // held: the loop reads its member
      for (const geometry_msgs::TransformStamped& t : message->transforms) {
        meta.tf.Add(t.header.frame_id, t.child_frame_id, ToIsometry(t.transform));
      }
      continue;
    }
    if (topic == options.joint_states_topic) {
      const auto joints = Instantiate<sensor_msgs::JointState>(m, bags);
      ++meta.joint_messages;
      if (meta.joint_names.empty()) meta.joint_names = joints->name;
      if (joints->name == meta.joint_names && joints->position.size() == joints->name.size()) {
        meta.joints.push_back({Ns(joints->header.stamp), joints->position});
      }
      continue;
    }
    for (size_t i = 0; i < cameras.size(); ++i) {
      const BagCameraTopics& c = cameras[i];
      CameraMeta& cm = meta.cameras[i];
      if (topic == c.color_topic || topic == c.depth_topic) {
        const bool colour = topic == c.color_topic;
        std::string& encoding = colour ? cm.color_encoding : cm.depth_encoding;
        if (encoding.empty()) encoding = EncodingOf(m, bags);
        const int64_t ns = StampOf(m, bags);
        (colour ? cm.color_ns : cm.depth_ns).push_back(ns);
        (colour ? cm.color_recorded : cm.depth_recorded)[ns] = m.getTime();
      } else if (topic == c.color_info_topic && !cm.color_info) {
        cm.color_info = *Instantiate<sensor_msgs::CameraInfo>(m, bags);
      } else if (topic == c.depth_info_topic && !cm.depth_info) {
        cm.depth_info = *Instantiate<sensor_msgs::CameraInfo>(m, bags);
      } else if (topic == c.color_extrinsics_topic && !cm.color_extrinsics) {
        cm.color_extrinsics = ToIsometry(*Instantiate<geometry_msgs::Transform>(m, bags));
      } else if (topic == c.depth_extrinsics_topic && !cm.depth_extrinsics) {
        cm.depth_extrinsics = ToIsometry(*Instantiate<geometry_msgs::Transform>(m, bags));
      } else if (topic == c.depth_units_topic) {
        // A float32 of the Viewer (1e-4 arrives as 9.99999975e-05): its 7 significant digits.
        cm.depth_unit_m = std::stod(FormatNumber(Instantiate<std_msgs::Float32>(m, bags)->data));
      }
    }
  }
  for (CameraMeta& cm : meta.cameras) {
    std::sort(cm.color_ns.begin(), cm.color_ns.end());
    std::sort(cm.depth_ns.begin(), cm.depth_ns.end());
  }
  return meta;
}

// Intrinsics from a camera_info (plumb_bob / rational_polynomial / Brown Conrady: k1 k2 p1 p2 k3; the rational
// model's k4..k6 must be 0).
CameraIntrinsics IntrinsicsOf(const sensor_msgs::CameraInfo& info, const std::string& where) {
  CameraIntrinsics k;
  k.width = static_cast<int>(info.width);
  k.height = static_cast<int>(info.height);
  k.fx = info.K[0];
  k.fy = info.K[4];
  k.cx = info.K[2];
  k.cy = info.K[5];
  std::string model = info.distortion_model;
  std::transform(model.begin(), model.end(), model.begin(), ::tolower);
  const bool known = model.empty() || model == "plumb_bob" || model == "rational_polynomial" ||
                     model == "brown_conrady" || model == "brown conrady" || model == "inverse brown conrady" ||
                     model == "none";
  if (!known) {
    throw InputError(where, "distortion_model", "plumb_bob, rational_polynomial or Brown Conrady (k1 k2 p1 p2 k3)",
                     "'" + info.distortion_model + "'");
  }
  bool any = false;
  for (size_t i = 0; i < info.D.size(); ++i) {
    if (i < 5) {
      k.distortion[i] = info.D[i];
    } else if (info.D[i] != 0) {
      throw InputError(where, "D", "at most 5 non-zero coefficients (k1 k2 p1 p2 k3)",
                       "D[" + std::to_string(i) + "] = " + std::to_string(info.D[i]));
    }
    any = any || info.D[i] != 0;
  }
  k.distortion_model = any ? DistortionModel::kOpenCv : DistortionModel::kNone;
  k.Check(where);
  return k;
}

// The index of the stamp in `sorted` nearest to `ns` within `tolerance_ns`, or -1.
int64_t Nearest(const std::vector<int64_t>& sorted, int64_t ns, int64_t tolerance_ns) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), ns);
  int64_t best = -1, best_gap = tolerance_ns + 1;
  for (auto candidate : {it, it == sorted.begin() ? sorted.end() : it - 1}) {
    if (candidate == sorted.end()) continue;
    const int64_t gap = std::abs(*candidate - ns);
    if (gap < best_gap) best_gap = gap, best = candidate - sorted.begin();
  }
  return best;
}

// Per frame and camera the stamps of its colour and depth images; the reference camera's clock.
struct Frames {
  std::vector<int64_t> reference_ns;
  std::vector<std::vector<int64_t>> color_ns, depth_ns;  // [camera][frame]
};

Frames PairFrames(const Meta& meta, const RosbagImportOptions& options, RosbagImportSummary* summary) {
  const int64_t tolerance = static_cast<int64_t>(options.sync_tolerance_ms * kNsPerMs);
  const size_t num_cameras = meta.cameras.size();
  Frames frames;
  frames.color_ns.resize(num_cameras);
  frames.depth_ns.resize(num_cameras);
  std::vector<std::set<int64_t>> used_color(num_cameras), used_depth(num_cameras);
  for (int64_t reference : meta.cameras[0].color_ns) {
    if (options.max_frames > 0 && static_cast<int64_t>(frames.reference_ns.size()) >= options.max_frames) break;
    std::vector<int64_t> colour(num_cameras), depth(num_cameras);  // indices into the camera's stamps
    bool complete = true;
    for (size_t c = 0; c < num_cameras && complete; ++c) {
      const CameraMeta& cm = meta.cameras[c];
      const int64_t ci = Nearest(cm.color_ns, reference, tolerance);
      const int64_t di = ci < 0 ? -1 : Nearest(cm.depth_ns, cm.color_ns[ci], tolerance);
      complete = ci >= 0 && di >= 0 && !used_color[c].count(ci) && !used_depth[c].count(di);
      if (!complete) break;
      colour[c] = ci;
      depth[c] = di;
      BagCameraSummary& cs = summary->cameras[c];
      cs.max_sync_offset_ms = std::max({cs.max_sync_offset_ms, std::abs(cm.color_ns[ci] - cm.depth_ns[di]) / 1e6,
                                        std::abs(cm.color_ns[ci] - reference) / 1e6});
    }
    if (!complete) {
      ++summary->reference_frames_dropped;
      continue;
    }
    for (size_t c = 0; c < num_cameras; ++c) {
      used_color[c].insert(colour[c]);
      used_depth[c].insert(depth[c]);
      frames.color_ns[c].push_back(meta.cameras[c].color_ns[colour[c]]);
      frames.depth_ns[c].push_back(meta.cameras[c].depth_ns[depth[c]]);
    }
    frames.reference_ns.push_back(reference);
  }
  for (size_t c = 0; c < num_cameras; ++c) {
    BagCameraSummary& cs = summary->cameras[c];
    cs.color_messages = static_cast<int64_t>(meta.cameras[c].color_ns.size());
    cs.depth_messages = static_cast<int64_t>(meta.cameras[c].depth_ns.size());
    cs.color_unpaired = cs.color_messages - static_cast<int64_t>(frames.reference_ns.size());
    cs.depth_unpaired = cs.depth_messages - static_cast<int64_t>(frames.reference_ns.size());
  }
  summary->frames = static_cast<int64_t>(frames.reference_ns.size());
  return frames;
}

// How a camera's depth becomes colour-registered depth.
struct CameraPlan {
  CameraIntrinsics colour, depth;
  bool register_depth = false;
  Eigen::Isometry3d colour_from_depth = Eigen::Isometry3d::Identity();
  double written_scale_m = kRosDepthUnitM;  // depth_scale_m of the rig
  std::string color_frame;
};

CameraPlan PlanCamera(const Bags& bags, const BagCameraTopics& topics, const CameraMeta& cm, const Meta& meta,
                      const RosbagImportOptions& options, BagCameraSummary* summary) {
  const std::string colour_where = BagOf(bags, topics.color_topic) + ": " + topics.color_topic;
  if (cm.color_ns.empty())
    throw InputError(BagOf(bags, topics.color_topic), topics.color_topic, "colour images", "none");
  if (cm.depth_ns.empty())
    throw InputError(BagOf(bags, topics.depth_topic), topics.depth_topic, "depth images", "none");
  if (!cm.color_info) {
    throw InputError(BagOf(bags, topics.color_topic), topics.color_info_topic,
                     "a sensor_msgs/CameraInfo of " + topics.color_topic, "none");
  }
  CameraPlan plan;
  plan.colour = IntrinsicsOf(*cm.color_info, BagOf(bags, topics.color_info_topic) + ": " + topics.color_info_topic);
  plan.color_frame = cm.color_info->header.frame_id;
  const bool depth_is_float = cm.depth_encoding.rfind("32FC1", 0) == 0;
  plan.written_scale_m = depth_is_float ? options.depth_scale_m : cm.depth_unit_m;
  summary->color_encoding = cm.color_encoding;
  summary->depth_encoding = cm.depth_encoding;
  CheckColourEncoding(cm.color_encoding, TypeOf(bags, topics.color_topic) == "sensor_msgs/CompressedImage",
                      colour_where);
  CheckDepthEncoding(cm.depth_encoding, TypeOf(bags, topics.depth_topic) == "sensor_msgs/CompressedImage",
                     BagOf(bags, topics.depth_topic) + ": " + topics.depth_topic);
  if (!(cm.depth_unit_m > 0 && std::isfinite(cm.depth_unit_m))) {
    throw InputError(BagOf(bags, topics.depth_units_topic), topics.depth_units_topic, "a positive depth unit (metres)",
                     FormatNumber(cm.depth_unit_m));
  }
  if (topics.depth_aligned) {
    summary->registration = "aligned (" + topics.depth_topic + ")";
    plan.depth = plan.colour;
    return plan;
  }
  if (!cm.depth_info) {
    throw InputError(BagOf(bags, topics.depth_topic), topics.depth_info_topic,
                     "a sensor_msgs/CameraInfo of " + topics.depth_topic + " (or an aligned depth topic)", "none");
  }
  plan.depth = IntrinsicsOf(*cm.depth_info, BagOf(bags, topics.depth_info_topic) + ": " + topics.depth_info_topic);
  const std::string depth_frame = cm.depth_info->header.frame_id;
  if (cm.color_extrinsics) {  // Viewer: stream_from_reference of each stream (the reference's own may be absent)
    plan.colour_from_depth =
        *cm.color_extrinsics * cm.depth_extrinsics.value_or(Eigen::Isometry3d::Identity()).inverse();
    summary->registration = "reprojected with the streams' extrinsics (" + topics.color_extrinsics_topic + ")";
  } else if (std::optional<Eigen::Isometry3d> t = meta.tf.Lookup(plan.color_frame, depth_frame)) {
    plan.colour_from_depth = *t;
    summary->registration = "reprojected with " + plan.color_frame + " <- " + depth_frame + " from /tf_static";
  } else {
    throw InputError(BagOf(bags, topics.depth_topic), topics.depth_topic,
                     "depth aligned to colour, or a transform between '" + plan.color_frame + "' and '" + depth_frame +
                         "' in /tf_static",
                     "none (record /tf_static or the aligned_depth_to_color topic)");
  }
  plan.register_depth = true;
  return plan;
}

std::string FramePath(const std::string& folder, const std::string& camera, const char* kind, int64_t frame,
                      const char* extension) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld%s", static_cast<long long>(frame), extension);
  return (fs::path(folder) / camera / kind / name).string();
}

// A colour message decoded (checked against the camera_info's size); `bytes` holds the compressed transport's JPEG
// or PNG as it was, written as it is.
struct DecodedColour {
  ColorImage image;
  std::string bytes;
  const char* extension = ".png";
};

DecodedColour DecodeColourMessage(const rosbag::MessageInstance& m, const Bags& bags, const CameraPlan& plan,
                                  const std::string& where) {
  DecodedColour out;
  if (m.getDataType() == "sensor_msgs/CompressedImage") {
    const auto message = Instantiate<sensor_msgs::CompressedImage>(m, bags);
    CheckColourEncoding(message->format, true, where);
    const bool jpeg =
        message->format.find("jpeg") != std::string::npos || message->format.find("jpg") != std::string::npos;
    const cv::Mat bytes(1, static_cast<int>(message->data.size()), CV_8UC1, const_cast<uint8_t*>(message->data.data()));
    const cv::Mat decoded = message->data.empty() ? cv::Mat() : cv::imdecode(bytes, cv::IMREAD_COLOR);
    if (decoded.empty())
      throw InputError(where, "data", "a decodable " + message->format + " image", "undecodable bytes");
    out.image.width = decoded.cols;
    out.image.height = decoded.rows;
    out.image.rgb.resize(static_cast<size_t>(decoded.cols) * decoded.rows * 3);
    cv::Mat rgb(decoded.rows, decoded.cols, CV_8UC3, out.image.rgb.data());
    cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
    out.bytes.assign(message->data.begin(), message->data.end());
    out.extension = jpeg ? ".jpg" : ".png";
  } else {
    const auto message = Instantiate<sensor_msgs::Image>(m, bags);
    out.image = DecodeColor({static_cast<int>(message->width), static_cast<int>(message->height), message->encoding,
                             message->is_bigendian != 0, message->step, message->data.data(), message->data.size()},
                            where);
  }
  if (out.image.width != plan.colour.width || out.image.height != plan.colour.height) {
    throw InputError(
        where, "image size",
        std::to_string(plan.colour.width) + "x" + std::to_string(plan.colour.height) + " (its camera_info)",
        std::to_string(out.image.width) + "x" + std::to_string(out.image.height));
  }
  return out;
}

// A depth message decoded to metres, registered to colour when needed, quantised to the written unit. With
// `as_received`: the compressedDepth transport's PNG where it holds the written values already (16-bit depth aligned
// to colour, in its own unit: the decoded image's pixels exactly), to be written as it is; else left empty.
DepthImage DecodeDepthMessage(const rosbag::MessageInstance& m, const Bags& bags, const CameraPlan& plan,
                              const CameraMeta& cm, const std::string& where, int64_t* out_of_range,
                              std::string* as_received = nullptr) {
  std::vector<float> depth_m;
  int width = 0, height = 0;
  if (m.getDataType() == "sensor_msgs/CompressedImage") {
    const auto message = Instantiate<sensor_msgs::CompressedImage>(m, bags);
    depth_m = DecodeCompressedDepthM(message->format, message->data.data(), message->data.size(), cm.depth_unit_m,
                                     &width, &height, where);
    if (as_received != nullptr && !plan.register_depth && plan.written_scale_m == cm.depth_unit_m) {
      *as_received = CompressedDepthValuesPng(message->format, message->data.data(), message->data.size());
    }
  } else {
    const auto message = Instantiate<sensor_msgs::Image>(m, bags);
    width = static_cast<int>(message->width);
    height = static_cast<int>(message->height);
    depth_m = DecodeDepthM({width, height, message->encoding, message->is_bigendian != 0, message->step,
                            message->data.data(), message->data.size()},
                           cm.depth_unit_m, where);
  }
  if (width != plan.depth.width || height != plan.depth.height) {
    throw InputError(where, "image size",
                     std::to_string(plan.depth.width) + "x" + std::to_string(plan.depth.height) +
                         (plan.register_depth ? " (its camera_info)" : " (the colour camera_info: aligned depth)"),
                     std::to_string(width) + "x" + std::to_string(height));
  }
  if (plan.register_depth) depth_m = RegisterDepth(depth_m, plan.depth, plan.colour, plan.colour_from_depth);
  return QuantiseDepth(depth_m, plan.colour.width, plan.colour.height, plan.written_scale_m, out_of_range);
}

bool HasFrame(const std::string& folder, const std::string& camera, const char* kind, int64_t frame) {
  return fs::exists(FramePath(folder, camera, kind, frame, ".png")) ||
         fs::exists(FramePath(folder, camera, kind, frame, ".jpg"));
}

// What the folder was imported from: the bags (absolute paths and sizes), the topics and the options. The PNG level
// is left out: it changes the files' bytes, not their pixels (and folders of imports before it still resume).
std::string Fingerprint(const RosbagImportInput& input, const std::vector<BagCameraTopics>& cameras,
                        const RosbagImportOptions& options) {
  std::ostringstream text;
  text.precision(17);
  for (const std::string& bag : input.bags)
    text << "bag " << fs::absolute(bag).string() << " " << fs::file_size(bag) << "\n";
  for (const BagCameraTopics& c : cameras) {
    text << "camera " << c.name << " " << c.color_topic << " " << c.depth_topic << " " << c.color_info_topic << " "
         << c.depth_info_topic << (c.depth_aligned ? " aligned" : "") << "\n";
  }
  RosbagImportOptions copy = options;
  copy.VisitFields([&](const auto& field) {
    if (std::string(field.name) != "png_compression") text << field.name << " " << *field.value << "\n";
  });
  return text.str();
}

void PrepareFolder(const std::string& folder, const std::string& fingerprint) {
  CreateOutputFolders(folder);  // removed if the run fails
  const fs::path marker = fs::path(folder) / kMarker;
  RemoveStaleTemporaries(marker.string());
  if (fs::exists(marker)) {
    if (ReadFileToString(marker.string()) != fingerprint) {
      throw InputError(folder + ": holds an import of other bags, topics or options (" + marker.string() +
                       "); remove the folder or choose another");
    }
  } else if (!fs::is_empty(folder)) {
    throw InputError(folder + ": not empty and not an import; choose an empty or new folder");
  } else {
    WriteFileAtomically(marker.string(), fingerprint);
  }
}

// The rig: colour intrinsics, the written depth unit, poses from /tf_static when every camera is in one tree.
Rig MakeRig(const std::vector<BagCameraTopics>& cameras, const std::vector<CameraPlan>& plans, const Meta& meta,
            RosbagImportSummary* summary) {
  std::set<std::string> roots;
  bool all_known = true;
  for (const CameraPlan& plan : plans) {
    std::string root;
    meta.tf.RootFromFrame(plan.color_frame, &root);
    roots.insert(root);
    all_known = all_known && meta.tf.Knows(plan.color_frame);
  }
  const bool posed = all_known && roots.size() == 1;
  Rig rig;
  for (size_t c = 0; c < cameras.size(); ++c) {
    RigCamera camera;
    camera.name = cameras[c].name;
    camera.intrinsics = plans[c].colour;
    camera.depth_scale_m = plans[c].written_scale_m;
    std::string root;
    camera.static_world_from_camera =
        posed ? meta.tf.RootFromFrame(plans[c].color_frame, &root) : Eigen::Isometry3d::Identity();
    summary->cameras[c].extrinsics =
        posed ? "/tf_static (world = frame '" + *roots.begin() + "', camera = '" + plans[c].color_frame + "')"
        : cameras.size() == 1 ? "identity (world = the camera; its frame is not in /tf_static)"
                              : "identity: the cameras are not in one /tf_static tree (run p4d calibrate)";
    rig.cameras.push_back(camera);
  }
  return rig;
}

void WriteTables(const std::string& folder, const Frames& frames, const Meta& meta, const RosbagImportOptions& options,
                 RosbagImportSummary* summary) {
  std::ostringstream times;
  times << "# frame seconds (header stamps of the first camera's colour images)\n";
  for (size_t f = 0; f < frames.reference_ns.size(); ++f) {
    times << f << " " << std::fixed;
    times.precision(9);
    times << frames.reference_ns[f] / kNsPerS << "\n";
  }
  WriteFileAtomically((fs::path(folder) / "timestamps.txt").string(), times.str());
  summary->joint_state_messages = meta.joint_messages;
  summary->joint_names = meta.joint_names;
  if (meta.joints.empty()) return;
  std::vector<JointSample> joints = meta.joints;
  std::sort(joints.begin(), joints.end(), [](const JointSample& a, const JointSample& b) { return a.ns < b.ns; });
  std::vector<int64_t> stamps;
  for (const JointSample& j : joints) stamps.push_back(j.ns);
  std::ostringstream proprio;
  proprio.precision(17);
  proprio << "# frame";
  for (const std::string& joint : meta.joint_names) proprio << ", " << joint;
  proprio << "\n";
  const int64_t tolerance = static_cast<int64_t>(options.joint_tolerance_ms * kNsPerMs);
  for (size_t f = 0; f < frames.reference_ns.size(); ++f) {
    int64_t i = Nearest(stamps, frames.reference_ns[f], tolerance);
    if (i < 0) {
      ++summary->frames_without_joint_state;
      i = Nearest(stamps, frames.reference_ns[f], std::numeric_limits<int64_t>::max() / 2);
    }
    proprio << f;
    for (double q : joints[i].positions) proprio << ", " << q;
    proprio << "\n";
  }
  WriteFileAtomically((fs::path(folder) / "proprio.csv").string(), proprio.str());
}

// The second pass: every colour and depth image a frame uses, written (frames already written are kept): JPEG and
// PNG bytes as they arrived where they hold the written pixels, other images as PNGs at `png_compression`.
void WriteImages(const Bags& bags, const std::vector<BagCameraTopics>& cameras, const std::vector<CameraPlan>& plans,
                 const Meta& meta, const Frames& frames, const std::string& folder, int png_compression,
                 RosbagImportSummary* summary, Progress* progress) {
  // (topic, stamp) -> (camera, frame), for the images still to write.
  std::map<std::pair<std::string, int64_t>, std::pair<size_t, int64_t>> wanted;
  std::vector<std::string> topics;
  for (size_t c = 0; c < cameras.size(); ++c) {
    for (const char* kind : {"rgb", "depth"}) CreateOutputFolders((fs::path(folder) / cameras[c].name / kind).string());
    topics.push_back(cameras[c].color_topic);
    topics.push_back(cameras[c].depth_topic);
  }
  // A frame is kept when every camera's colour and depth image are there from an earlier run.
  summary->frames_kept = 0;
  for (size_t f = 0; f < frames.reference_ns.size(); ++f) {
    const int64_t frame = static_cast<int64_t>(f);
    bool kept = true;
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (!HasFrame(folder, cameras[c].name, "rgb", frame)) {
        wanted[{cameras[c].color_topic, frames.color_ns[c][f]}] = {c, frame};
        kept = false;
      }
      if (!HasFrame(folder, cameras[c].name, "depth", frame)) {
        wanted[{cameras[c].depth_topic, frames.depth_ns[c][f]}] = {c, frame};
        kept = false;
      }
    }
    summary->frames_kept += kept;
  }
  ProgressStart(progress, "import", static_cast<int64_t>(wanted.size()));
  const auto view = ViewOf(bags, topics);
  for (const rosbag::MessageInstance& m : *view) {
    if (wanted.empty()) break;
    const auto it = wanted.find({m.getTopic(), StampOf(m, bags)});
    if (it == wanted.end()) continue;
    const auto [c, frame] = it->second;
    const std::string where = BagOf(bags, m.getTopic()) + ": " + m.getTopic();
    if (m.getTopic() == cameras[c].color_topic) {
      const DecodedColour colour = DecodeColourMessage(m, bags, plans[c], where);
      const std::string path = FramePath(folder, cameras[c].name, "rgb", frame, colour.extension);
      if (colour.bytes.empty()) {
        SaveColorPng(colour.image, path, png_compression);
      } else {
        WriteFileAtomically(path, colour.bytes);
      }
    } else {
      std::string as_received;
      const DepthImage depth = DecodeDepthMessage(m, bags, plans[c], meta.cameras[c], where,
                                                  &summary->cameras[c].depth_out_of_range, &as_received);
      const std::string path = FramePath(folder, cameras[c].name, "depth", frame, ".png");
      if (as_received.empty()) {
        SaveDepthPng(depth, path, png_compression);
      } else {
        WriteFileAtomically(path, as_received);
      }
    }
    wanted.erase(it);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  P4D_CHECK(wanted.empty(), "an image found in the first pass was not found in the second");
}

// A recording read up to its frames: what import and the bag episodes share.
struct Recording {
  Bags bags;
  std::vector<BagCameraTopics> cameras;
  Meta meta;
  std::vector<CameraPlan> plans;
  Frames frames;
  RosbagImportSummary summary;
};

std::shared_ptr<Recording> ReadRecording(const std::vector<std::string>& bag_paths,
                                         const std::vector<BagCameraTopics>& given,
                                         const RosbagImportOptions& options) {
  if (bag_paths.empty()) throw InputError("import rosbag: expected at least one BAG, found none");
  auto r = std::make_shared<Recording>();
  r->bags = OpenBags(bag_paths);
  r->cameras = given;
  r->summary.layout = "--topics";
  if (r->cameras.empty()) {
    r->cameras = DetectBagCameras(r->bags.topics, &r->summary.layout);
    if (r->cameras.empty()) {
      throw InputError(r->bags.paths.front(), "topics",
                       "the realsense-ros or RealSense Viewer topics of a colour and a depth camera (or --topics)",
                       std::to_string(r->bags.topics.size()) + " topics, none of them such");
    }
  }
  for (const BagCameraTopics& c : r->cameras) {
    for (const std::string* topic : {&c.color_topic, &c.depth_topic}) {
      const std::string type = TypeOf(r->bags, *topic);
      if (type != "sensor_msgs/Image" && type != "sensor_msgs/CompressedImage") {
        throw InputError(r->bags.paths.front(), *topic, "a topic of sensor_msgs/Image or CompressedImage",
                         type.empty() ? "no such topic in the bags" : "a topic of " + type);
      }
    }
    BagCameraSummary camera;
    camera.name = c.name;
    camera.color_topic = c.color_topic;
    camera.depth_topic = c.depth_topic;
    r->summary.cameras.push_back(camera);
  }
  r->meta = ReadMeta(r->bags, r->cameras, options);
  for (size_t c = 0; c < r->cameras.size(); ++c) {
    r->plans.push_back(
        PlanCamera(r->bags, r->cameras[c], r->meta.cameras[c], r->meta, options, &r->summary.cameras[c]));
  }
  r->frames = PairFrames(r->meta, options, &r->summary);
  if (r->frames.reference_ns.empty()) {
    throw InputError(
        r->bags.paths.front(), r->cameras[0].color_topic,
        "frames with every camera's colour and depth within " + FormatNumber(options.sync_tolerance_ms) + " ms",
        "none (" + std::to_string(r->summary.reference_frames_dropped) + " colour images without them)");
  }
  return r;
}

// A bag read as an episode: each frame's images decoded from the bag when asked for (no files written).
class BagFrameSource : public FrameSource {
 public:
  explicit BagFrameSource(std::shared_ptr<Recording> recording) : r_(std::move(recording)) {}

  RgbdFrame Load(const Episode& /*episode*/, int camera, int frame_index, bool color, bool depth) const override {
    std::lock_guard<std::mutex> lock(mutex_);  // rosbag::Bag reads through one file position
    RgbdFrame frame;
    const BagCameraTopics& topics = r_->cameras[camera];
    const CameraMeta& cm = r_->meta.cameras[camera];
    if (color) {
      const int64_t ns = r_->frames.color_ns[camera][frame_index];
      Find(topics.color_topic, ns, cm.color_recorded.at(ns), [&](const rosbag::MessageInstance& m) {
        frame.color = DecodeColourMessage(m, r_->bags, r_->plans[camera], Where(topics.color_topic, ns)).image;
      });
    }
    if (depth) {
      const int64_t ns = r_->frames.depth_ns[camera][frame_index];
      int64_t out_of_range = 0;
      Find(topics.depth_topic, ns, cm.depth_recorded.at(ns), [&](const rosbag::MessageInstance& m) {
        frame.depth =
            DecodeDepthMessage(m, r_->bags, r_->plans[camera], cm, Where(topics.depth_topic, ns), &out_of_range);
      });
    }
    return frame;
  }

  std::string DepthName(int camera, int frame_index) const override {
    return Where(r_->cameras[camera].depth_topic, r_->frames.depth_ns[camera][frame_index]);
  }

 private:
  std::string Where(const std::string& topic, int64_t ns) const {
    return BagOf(r_->bags, topic) + ": " + topic + " at " + FormatStamp(ns);
  }
  // Calls `use` with the message of `topic` stamped `ns` (recorded at `recorded`).
  template <typename Use>
  void Find(const std::string& topic, int64_t ns, const ros::Time& recorded, Use&& use) const {
    rosbag::View view;
    for (const auto& bag : r_->bags.bags) view.addQuery(*bag, rosbag::TopicQuery(topic), recorded, recorded);
    for (const rosbag::MessageInstance& m : view) {
      if (StampOf(m, r_->bags) == ns) return use(m);
    }
    P4D_CHECK(false, "a message of the first pass is gone from the bag: " + Where(topic, ns));
  }

  std::shared_ptr<Recording> r_;
  mutable std::mutex mutex_;
};

Episode OpenBagEpisode(const std::string& file, const EpisodeOptions& options) {
  RosbagImportOptions import;
  import.sync_tolerance_ms = options.rosbag_sync_tolerance_ms;
  std::shared_ptr<Recording> r = ReadRecording({file}, {}, import);
  Episode episode;
  episode.path = file;
  episode.layout = "rosbag";
  episode.rig = MakeRig(r->cameras, r->plans, r->meta, &r->summary);
  const size_t frames = r->frames.reference_ns.size();
  for (size_t f = 0; f < frames; ++f) {
    episode.frames.push_back(static_cast<int64_t>(f));
    episode.timestamps_s.push_back(r->frames.reference_ns[f] / kNsPerS);
  }
  episode.files.assign(r->cameras.size(), std::vector<FrameFiles>(frames));
  episode.intrinsics_source = "camera_info (" + r->summary.layout + " layout)";
  for (const BagCameraSummary& c : r->summary.cameras) {
    episode.depth_source += (episode.depth_source.empty() ? "" : "; ") + c.name + ": " + c.registration;
  }
  episode.unassociated_frames = r->summary.reference_frames_dropped;
  episode.frame_source = std::make_shared<BagFrameSource>(r);
  return episode;
}

}  // namespace

void RosbagImportOptions::Check() const { CheckFields(*this, "RosbagImportOptions"); }

RosbagImportSummary RunRosbagImport(const RosbagImportInput& input, const RosbagImportOptions& options,
                                    Progress* progress) {
  options.Check();
  const std::shared_ptr<Recording> r = ReadRecording(input.bags, input.cameras, options);
  RosbagImportSummary& summary = r->summary;
  PrepareFolder(input.output, Fingerprint(input, r->cameras, options));
  WriteImages(r->bags, r->cameras, r->plans, r->meta, r->frames, input.output, options.png.png_compression, &summary,
              progress);
  WriteTables(input.output, r->frames, r->meta, options, &summary);
  WriteRig(MakeRig(r->cameras, r->plans, r->meta, &summary), (fs::path(input.output) / "rig.yaml").string());
  return summary;
}

void RegisterRosbagEpisodes() { RegisterBagEpisodeOpener(&OpenBagEpisode); }

void WriteRawRgbdBag(const Episode& episode, int camera, int num_frames, const std::string& path) {
  if (camera < 0 || camera >= episode.num_cameras()) {
    throw InputError(episode.path, "camera", "one of its " + std::to_string(episode.num_cameras()) + " cameras",
                     std::to_string(camera));
  }
  if (num_frames < 1 || num_frames > episode.num_frames()) {
    throw InputError(episode.path, "frames", "1 to its " + std::to_string(episode.num_frames()) + " frames",
                     std::to_string(num_frames));
  }
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  const CameraIntrinsics& k = rig_camera.intrinsics;
  const std::string ns = "/" + rig_camera.name, frame_id = rig_camera.name + "_color_optical_frame";
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame_id;
  info.width = static_cast<uint32_t>(k.width);
  info.height = static_cast<uint32_t>(k.height);
  info.K = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  info.distortion_model = "plumb_bob";
  info.D.assign(k.distortion.begin(), k.distortion.end());
  // Stamps: the episode's seconds, after 1.7e9 s when they start near 0 (ROS times are positive); else 30 fps.
  constexpr double kEpochS = 1.7e9, kFps = 30;
  const bool timed = static_cast<int>(episode.timestamps_s.size()) >= num_frames;
  const double offset_s = timed && episode.timestamps_s[0] >= kEpochS ? 0 : kEpochS;
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Write);
    for (int f = 0; f < num_frames; ++f) {
      const ros::Time when(offset_s + (timed ? episode.timestamps_s[f] : f / kFps));
      const RgbdFrame frame = LoadFrame(episode, camera, f);
      if (f == 0) {
        info.header.stamp = when;
        bag.write(ns + "/color/camera_info", when, info);
        bag.write(ns + "/aligned_depth_to_color/camera_info", when, info);
      }
      sensor_msgs::Image colour;
      colour.header.stamp = when;
      colour.header.frame_id = frame_id;
      colour.width = static_cast<uint32_t>(frame.color.width);
      colour.height = static_cast<uint32_t>(frame.color.height);
      colour.encoding = "rgb8";
      colour.step = colour.width * 3;
      colour.data = frame.color.rgb;
      bag.write(ns + "/color/image_raw", when, colour);
      sensor_msgs::Image depth;
      depth.header = colour.header;
      depth.width = static_cast<uint32_t>(frame.depth.width);
      depth.height = static_cast<uint32_t>(frame.depth.height);
      depth.encoding = "32FC1";
      depth.step = depth.width * sizeof(float);
      depth.data.resize(frame.depth.data.size() * sizeof(float));
      for (size_t i = 0; i < frame.depth.data.size(); ++i) {
        const float metres = static_cast<float>(frame.depth.data[i] * rig_camera.depth_scale_m);
        std::memcpy(depth.data.data() + i * sizeof(float), &metres, sizeof(float));  // little-endian, as ROS's
      }
      bag.write(ns + "/aligned_depth_to_color/image_raw", when, depth);
    }
    bag.close();
  } catch (const rosbag::BagException& e) {
    throw InputError(path, "bag", "a bag written", e.what());
  }
}

}  // namespace p4d
