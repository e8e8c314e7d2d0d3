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

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/folder_claim.h"
#include "geometry/episode.h"
#include "geometry/frame_name.h"
#include "geometry/rig.h"
#include "geometry/rosbag/bag_messages.h"
#include "geometry/rosbag/bag_reader.h"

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

Eigen::Isometry3d ToIsometry(const rosmsg::Transform& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  const auto& q = t.rotation_xyzw;
  m.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  m.translation() = Eigen::Vector3d(t.translation[0], t.translation[1], t.translation[2]);
  return m;
}

// What the first pass finds: per camera the image stamps, camera_info, units and transforms; joint states.
struct CameraMeta : CameraStamps {  // the image header stamps, sorted
  std::map<int64_t, int64_t> color_recorded, depth_recorded;  // header stamp -> the recorder's time, ns
  std::optional<rosmsg::CameraInfo> color_info, depth_info;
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

std::string EncodingOf(const BagMessage& m) {
  if (m.datatype() == "sensor_msgs/CompressedImage") return m.CompressedImage().format;
  return m.Image().encoding;
}

Meta ReadMeta(const BagReader& bags, const std::vector<BagCameraTopics>& cameras, const RosbagImportOptions& options) {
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
  bags.Read(topics, [&](const BagMessage& m) {
    const std::string& topic = m.topic();
    if (topic == "/tf_static") {
      for (const rosmsg::TransformStamped& t : m.TfMessage().transforms) {
        meta.tf.Add(t.header.frame_id, t.child_frame_id, ToIsometry(t.transform));
      }
      return true;
    }
    if (topic == options.joint_states_topic) {
      const rosmsg::JointState joints = m.JointState();
      ++meta.joint_messages;
      if (meta.joint_names.empty()) meta.joint_names = joints.name;
      if (joints.name == meta.joint_names && joints.position.size() == joints.name.size()) {
        meta.joints.push_back({joints.header.stamp_ns, joints.position});
      }
      return true;
    }
    for (size_t i = 0; i < cameras.size(); ++i) {
      const BagCameraTopics& c = cameras[i];
      CameraMeta& cm = meta.cameras[i];
      if (topic == c.color_topic || topic == c.depth_topic) {
        const bool colour = topic == c.color_topic;
        std::string& encoding = colour ? cm.color_encoding : cm.depth_encoding;
        if (encoding.empty()) encoding = EncodingOf(m);
        const int64_t ns = m.ImageStampNs();
        (colour ? cm.color_ns : cm.depth_ns).push_back(ns);
        (colour ? cm.color_recorded : cm.depth_recorded)[ns] = m.recorded_ns();
      } else if (topic == c.color_info_topic && !cm.color_info) {
        cm.color_info = m.CameraInfo();
      } else if (topic == c.depth_info_topic && !cm.depth_info) {
        cm.depth_info = m.CameraInfo();
      } else if (topic == c.color_extrinsics_topic && !cm.color_extrinsics) {
        cm.color_extrinsics = ToIsometry(m.Transform());
      } else if (topic == c.depth_extrinsics_topic && !cm.depth_extrinsics) {
        cm.depth_extrinsics = ToIsometry(m.Transform());
      } else if (topic == c.depth_units_topic) {
        // A float32 of the Viewer (1e-4 arrives as 9.99999975e-05): its 7 significant digits.
        cm.depth_unit_m = std::stod(FormatNumber(m.Float32()));
      }
    }
    return true;
  });
  for (CameraMeta& cm : meta.cameras) {
    std::sort(cm.color_ns.begin(), cm.color_ns.end());
    std::sort(cm.depth_ns.begin(), cm.depth_ns.end());
  }
  return meta;
}

// Intrinsics from a camera_info (plumb_bob / rational_polynomial / Brown Conrady: k1 k2 p1 p2 k3; the rational
// model's k4..k6 must be 0).
CameraIntrinsics IntrinsicsOf(const rosmsg::CameraInfo& info, const std::string& where) {
  CameraIntrinsics k;
  k.width = static_cast<int>(info.width);
  k.height = static_cast<int>(info.height);
  k.fx = info.k[0];
  k.fy = info.k[4];
  k.cx = info.k[2];
  k.cy = info.k[5];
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
  for (size_t i = 0; i < info.d.size(); ++i) {
    if (i < 5) {
      k.distortion[i] = info.d[i];
    } else if (info.d[i] != 0) {
      throw InputError(where, "D", "at most 5 non-zero coefficients (k1 k2 p1 p2 k3)",
                       "D[" + std::to_string(i) + "] = " + std::to_string(info.d[i]));
    }
    any = any || info.d[i] != 0;
  }
  k.distortion_model = any ? DistortionModel::kOpenCv : DistortionModel::kNone;
  k.Check(where);
  return k;
}

// The frames PairFrames (bag_layout.h) makes of the cameras' stamps; the summary's counts of them.
PairedFrames PairCameraFrames(const Meta& meta, const RosbagImportOptions& options, RosbagImportSummary* summary) {
  const std::vector<CameraStamps> stamps(meta.cameras.begin(), meta.cameras.end());
  PairedFrames frames =
      PairFrames(stamps, static_cast<int64_t>(options.sync_tolerance_ms * kNsPerMs), options.max_frames);
  summary->reference_frames_dropped = frames.reference_frames_dropped;
  for (size_t c = 0; c < meta.cameras.size(); ++c) {
    BagCameraSummary& cs = summary->cameras[c];
    cs.max_sync_offset_ms = frames.max_sync_offset_ms[c];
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

CameraPlan PlanCamera(const BagReader& bags, const BagCameraTopics& topics, const CameraMeta& cm, const Meta& meta,
                      const RosbagImportOptions& options, BagCameraSummary* summary) {
  const std::string colour_where = bags.FileOf(topics.color_topic) + ": " + topics.color_topic;
  if (cm.color_ns.empty())
    throw InputError(bags.FileOf(topics.color_topic), topics.color_topic, "colour images", "none");
  if (cm.depth_ns.empty())
    throw InputError(bags.FileOf(topics.depth_topic), topics.depth_topic, "depth images", "none");
  if (!cm.color_info) {
    throw InputError(bags.FileOf(topics.color_topic), topics.color_info_topic,
                     "a sensor_msgs/CameraInfo of " + topics.color_topic, "none");
  }
  CameraPlan plan;
  plan.colour = IntrinsicsOf(*cm.color_info, bags.FileOf(topics.color_info_topic) + ": " + topics.color_info_topic);
  plan.color_frame = cm.color_info->header.frame_id;
  const bool depth_is_float = cm.depth_encoding.rfind("32FC1", 0) == 0;
  plan.written_scale_m = depth_is_float ? options.depth_scale_m : cm.depth_unit_m;
  summary->color_encoding = cm.color_encoding;
  summary->depth_encoding = cm.depth_encoding;
  CheckColourEncoding(cm.color_encoding, TopicType(bags.topics(), topics.color_topic) == "sensor_msgs/CompressedImage",
                      colour_where);
  CheckDepthEncoding(cm.depth_encoding, TopicType(bags.topics(), topics.depth_topic) == "sensor_msgs/CompressedImage",
                     bags.FileOf(topics.depth_topic) + ": " + topics.depth_topic);
  if (!(cm.depth_unit_m > 0 && std::isfinite(cm.depth_unit_m))) {
    throw InputError(bags.FileOf(topics.depth_units_topic), topics.depth_units_topic, "a positive depth unit (metres)",
                     FormatNumber(cm.depth_unit_m));
  }
  if (topics.depth_aligned) {
    summary->registration = "aligned (" + topics.depth_topic + ")";
    plan.depth = plan.colour;
    return plan;
  }
  if (!cm.depth_info) {
    throw InputError(bags.FileOf(topics.depth_topic), topics.depth_info_topic,
                     "a sensor_msgs/CameraInfo of " + topics.depth_topic + " (or an aligned depth topic)", "none");
  }
  plan.depth = IntrinsicsOf(*cm.depth_info, bags.FileOf(topics.depth_info_topic) + ": " + topics.depth_info_topic);
  const std::string depth_frame = cm.depth_info->header.frame_id;
  if (cm.color_extrinsics) {  // Viewer: stream_from_reference of each stream (the reference's own may be absent)
    plan.colour_from_depth =
        *cm.color_extrinsics * cm.depth_extrinsics.value_or(Eigen::Isometry3d::Identity()).inverse();
    summary->registration = "reprojected with the streams' extrinsics (" + topics.color_extrinsics_topic + ")";
  } else if (std::optional<Eigen::Isometry3d> t = meta.tf.Lookup(plan.color_frame, depth_frame)) {
    plan.colour_from_depth = *t;
    summary->registration = "reprojected with " + plan.color_frame + " <- " + depth_frame + " from /tf_static";
  } else {
    throw InputError(bags.FileOf(topics.depth_topic), topics.depth_topic,
                     "depth aligned to colour, or a transform between '" + plan.color_frame + "' and '" + depth_frame +
                         "' in /tf_static",
                     "none (record /tf_static or the aligned_depth_to_color topic)");
  }
  plan.register_depth = true;
  return plan;
}

std::string FramePath(const std::string& folder, const std::string& camera, const char* kind, int64_t frame,
                      const char* extension) {
  return (fs::path(folder) / camera / kind / FrameFileName(frame, extension)).string();
}

// A colour message decoded (checked against the camera_info's size); `bytes` holds the compressed transport's JPEG
// or PNG as it was, written as it is.
struct DecodedColour {
  ColorImage image;
  std::string bytes;
  const char* extension = ".png";
};

DecodedColour DecodeColourMessage(const BagMessage& m, const CameraPlan& plan, const std::string& where) {
  DecodedColour out;
  if (m.datatype() == "sensor_msgs/CompressedImage") {
    const rosmsg::CompressedImage compressed = m.CompressedImage();
    const rosmsg::CompressedImage* message = &compressed;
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
    const rosmsg::Image image = m.Image();
    const rosmsg::Image* message = &image;
    out.image = DecodeColor({static_cast<int>(message->width), static_cast<int>(message->height), message->encoding,
                             message->is_bigendian, message->step, message->data.data(), message->data.size()},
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
DepthImage DecodeDepthMessage(const BagMessage& m, const CameraPlan& plan, const CameraMeta& cm,
                              const std::string& where, int64_t* out_of_range, std::string* as_received = nullptr) {
  std::vector<float> depth_m;
  int width = 0, height = 0;
  if (m.datatype() == "sensor_msgs/CompressedImage") {
    const rosmsg::CompressedImage compressed = m.CompressedImage();
    const rosmsg::CompressedImage* message = &compressed;
    depth_m = DecodeCompressedDepthM(message->format, message->data.data(), message->data.size(), cm.depth_unit_m,
                                     &width, &height, where);
    if (as_received != nullptr && !plan.register_depth && plan.written_scale_m == cm.depth_unit_m) {
      *as_received = CompressedDepthValuesPng(message->format, message->data.data(), message->data.size());
    }
  } else {
    const rosmsg::Image image = m.Image();
    const rosmsg::Image* message = &image;
    width = static_cast<int>(message->width);
    height = static_cast<int>(message->height);
    depth_m = DecodeDepthM({width, height, message->encoding, message->is_bigendian, message->step,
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
std::string Fingerprint(const BagReader& bags, const std::vector<BagCameraTopics>& cameras,
                        const RosbagImportOptions& options) {
  std::ostringstream text;
  text.precision(17);
  for (const std::string& bag : bags.files())
    text << "bag " << fs::absolute(bag).string() << " " << fs::file_size(bag) << "\n";
  for (const BagCameraTopics& c : cameras) {
    text << "camera " << c.name << " " << c.color_topic << " " << c.depth_topic << " " << c.color_info_topic << " "
         << c.depth_info_topic << (c.depth_aligned ? " aligned" : "") << "\n";
  }
  RosbagImportOptions copy = options;
  copy.VisitFields([&](const auto& field) {
    // Neither changes the frames written (the PNG level changes bytes, not pixels; the splits read are listed).
    const std::string name = field.name;
    if (name != "png_compression" && name != "skip_missing_splits") text << name << " " << *field.value << "\n";
  });
  return text.str();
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

void WriteTables(const std::string& folder, const PairedFrames& frames, const Meta& meta,
                 const RosbagImportOptions& options, RosbagImportSummary* summary) {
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
    int64_t i = NearestStamp(stamps, frames.reference_ns[f], tolerance);
    if (i < 0) {
      ++summary->frames_without_joint_state;
      i = NearestStamp(stamps, frames.reference_ns[f], std::numeric_limits<int64_t>::max() / 2);
    }
    proprio << f;
    for (double q : joints[i].positions) proprio << ", " << q;
    proprio << "\n";
  }
  WriteFileAtomically((fs::path(folder) / "proprio.csv").string(), proprio.str());
}

// The second pass: every colour and depth image a frame uses, written (frames already written are kept): JPEG and
// PNG bytes as they arrived where they hold the written pixels, other images as PNGs at `png_compression`.
void WriteImages(const BagReader& bags, const std::vector<BagCameraTopics>& cameras, const std::vector<CameraPlan>& plans,
                 const Meta& meta, const PairedFrames& frames, const std::string& folder, int png_compression,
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
  bags.Read(topics, [&](const BagMessage& m) {
    if (wanted.empty()) return false;
    const auto it = wanted.find({m.topic(), m.ImageStampNs()});
    if (it == wanted.end()) return true;
    const auto [c, frame] = it->second;
    const std::string where = bags.FileOf(m.topic()) + ": " + m.topic();
    if (m.topic() == cameras[c].color_topic) {
      const DecodedColour colour = DecodeColourMessage(m, plans[c], where);
      const std::string path = FramePath(folder, cameras[c].name, "rgb", frame, colour.extension);
      if (colour.bytes.empty()) {
        SaveColorPng(colour.image, path, png_compression);
      } else {
        WriteFileAtomically(path, colour.bytes);
      }
    } else {
      std::string as_received;
      const DepthImage depth =
          DecodeDepthMessage(m, plans[c], meta.cameras[c], where, &summary->cameras[c].depth_out_of_range, &as_received);
      const std::string path = FramePath(folder, cameras[c].name, "depth", frame, ".png");
      if (as_received.empty()) {
        SaveDepthPng(depth, path, png_compression);
      } else {
        WriteFileAtomically(path, as_received);
      }
    }
    wanted.erase(it);
    ProgressAdvance(progress);
    return true;
  });
  ProgressFinish(progress);
  P4D_CHECK(wanted.empty(), "an image found in the first pass was not found in the second");
}

// A recording read up to its frames: what import and the bag episodes share.
struct Recording {
  std::unique_ptr<BagReader> reader;
  std::vector<BagCameraTopics> cameras;
  Meta meta;
  std::vector<CameraPlan> plans;
  PairedFrames frames;
  RosbagImportSummary summary;
};

std::shared_ptr<Recording> ReadRecording(const std::vector<std::string>& bag_paths,
                                         const std::vector<BagCameraTopics>& given,
                                         const RosbagImportOptions& options) {
  auto r = std::make_shared<Recording>();
  r->reader = OpenBagReader(bag_paths, options.skip_missing_splits);
  const BagReader& bags = *r->reader;
  r->summary.storage = bags.storage();
  r->summary.files = bags.files();
  r->summary.missing_splits = bags.missing_files();
  r->summary.cut_short_bytes = bags.cut_short_bytes();
  r->cameras = ChooseBagCameras(
      bags.topics(), given, bags.files().front(), [&](const std::string& topic) { return bags.FileOf(topic); },
      &r->summary.layout);
  for (const BagCameraTopics& c : r->cameras) {
    BagCameraSummary camera;
    camera.name = c.name;
    camera.color_topic = c.color_topic;
    camera.depth_topic = c.depth_topic;
    r->summary.cameras.push_back(camera);
  }
  r->meta = ReadMeta(bags, r->cameras, options);
  for (size_t c = 0; c < r->cameras.size(); ++c) {
    r->plans.push_back(PlanCamera(bags, r->cameras[c], r->meta.cameras[c], r->meta, options, &r->summary.cameras[c]));
  }
  r->frames = PairCameraFrames(r->meta, options, &r->summary);
  if (r->frames.reference_ns.empty()) {
    throw InputError(
        bags.FileOf(r->cameras[0].color_topic), r->cameras[0].color_topic,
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
    std::lock_guard<std::mutex> lock(mutex_);  // rosbag::Bag and the MCAP chunk cache: one reader at a time
    RgbdFrame frame;
    const BagCameraTopics& topics = r_->cameras[camera];
    const CameraMeta& cm = r_->meta.cameras[camera];
    if (color) {
      const int64_t ns = r_->frames.color_ns[camera][frame_index];
      Find(topics.color_topic, ns, cm.color_recorded.at(ns), [&](const BagMessage& m) {
        frame.color = DecodeColourMessage(m, r_->plans[camera], Where(topics.color_topic, ns)).image;
      });
    }
    if (depth) {
      const int64_t ns = r_->frames.depth_ns[camera][frame_index];
      int64_t out_of_range = 0;
      Find(topics.depth_topic, ns, cm.depth_recorded.at(ns), [&](const BagMessage& m) {
        frame.depth = DecodeDepthMessage(m, r_->plans[camera], cm, Where(topics.depth_topic, ns), &out_of_range);
      });
    }
    return frame;
  }

  std::string DepthName(int camera, int frame_index) const override {
    return Where(r_->cameras[camera].depth_topic, r_->frames.depth_ns[camera][frame_index]);
  }

 private:
  std::string Where(const std::string& topic, int64_t ns) const {
    return r_->reader->FileOf(topic) + ": " + topic + " at " + FormatStamp(ns);
  }
  // Calls `use` with the message of `topic` stamped `ns` (recorded at `recorded`).
  template <typename Use>
  void Find(const std::string& topic, int64_t ns, int64_t recorded_ns, Use&& use) const {
    bool found = false;
    r_->reader->ReadAt(topic, recorded_ns, [&](const BagMessage& m) {
      if (m.ImageStampNs() != ns) return true;
      use(m);
      found = true;
      return false;
    });
    P4D_CHECK(found, "a message of the first pass is gone from the bag: " + Where(topic, ns));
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
  episode.layout = r->summary.storage.rfind("rosbag2", 0) == 0 ? EpisodeLayout::kRosbag2 : EpisodeLayout::kRosbag;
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


// A ROS 1 bag by its name, or a ROS 2 recording: a .mcap or .db3 file (or its .zstd of FILE compression), or a
// folder with metadata.yaml and no rig.yaml (a P4D episode folder may keep the metadata of its recording).
bool IsBagEpisodePath(const std::string& path) {
  if (fs::path(path).extension() == ".bag") return true;
  std::string name = fs::path(path).filename().string();
  const std::string zstd = ".zstd";
  if (name.size() > zstd.size() && name.compare(name.size() - zstd.size(), zstd.size(), zstd) == 0) {
    name.resize(name.size() - zstd.size());
  }
  const std::string extension = fs::path(name).extension().string();
  if (extension == ".mcap" || extension == ".db3") return true;
  const fs::path folder(path);
  return fs::is_directory(folder) && fs::is_regular_file(folder / "metadata.yaml") && !fs::exists(folder / "rig.yaml");
}

Episode OpenBagEpisodePath(const std::string& path, const EpisodeOptions& options) {
  if (fs::path(path).extension() == ".bag") {
    if (!fs::is_regular_file(path)) throw InputError(path, "episode", "a ROS 1 bag file", "no such file");
  } else if (!fs::exists(path)) {
    throw InputError(path, "episode", "a ROS 2 recording (.mcap or .db3)", "no such file");
  }
  return OpenBagEpisode(path, options);
}

}  // namespace

void RosbagImportOptions::Check() const { CheckFields(*this, "RosbagImportOptions"); }

RosbagImportSummary RunRosbagImport(const RosbagImportInput& input, const RosbagImportOptions& options,
                                    Progress* progress) {
  options.Check();
  const std::shared_ptr<Recording> r = ReadRecording(input.bags, input.cameras, options);
  RosbagImportSummary& summary = r->summary;
  CreateOutputFolders(input.output);  // removed if the run fails
  ClaimFolder(input.output, kMarker, Fingerprint(*r->reader, r->cameras, options),
              "an import of other bags, topics or options", "an import");
  WriteImages(*r->reader, r->cameras, r->plans, r->meta, r->frames, input.output, options.png.png_compression, &summary,
              progress);
  WriteTables(input.output, r->frames, r->meta, options, &summary);
  WriteRig(MakeRig(r->cameras, r->plans, r->meta, &summary), (fs::path(input.output) / "rig.yaml").string());
  return summary;
}

EpisodeFormat RosbagEpisodeFormat() { return {"rosbag", &IsBagEpisodePath, &OpenBagEpisodePath}; }

std::string DescribeRecording(const std::vector<std::string>& paths) {
  const std::unique_ptr<BagReader> reader = OpenBagReader(paths, /*skip_missing_splits=*/true);
  const RecordingSummary s = reader->Summary();
  std::ostringstream text;
  text << "storage: " << s.storage << (s.compression.empty() ? "" : " (compression " + s.compression + ")") << "\n";
  for (const std::string& file : s.files) text << "file: " << file << "\n";
  for (const std::string& file : s.missing) text << "missing split: " << file << "\n";
  if (reader->cut_short_bytes() > 0) {
    text << "cut short: the last " << reader->cut_short_bytes() << " bytes hold a record cut short (not read)\n";
  }
  int64_t messages = 0;
  for (const RecordingSummary::Topic& t : s.topics) messages += t.messages;
  text << "messages: " << messages << "\n";
  text << "time: " << FormatStamp(s.start_ns) << " to " << FormatStamp(s.end_ns) << " ("
       << FormatNumber((s.end_ns - s.start_ns) / kNsPerS) << " s)\n";
  text << "topics: " << s.topics.size() << "\n";
  for (const RecordingSummary::Topic& t : s.topics) {
    text << "  " << t.name << " | " << (t.type.empty() ? "(no schema)" : t.type) << " | " << t.messages
         << " messages\n";
  }
  return text.str();
}

}  // namespace p4d
