// ROS 2 recordings behind BagReader (bag_reader.h): geometry/rosbag2/ reads the files, its CDR decoders the
// messages. Type names are read with or without "/msg/" and given in ROS 1's spelling to the layouts.
#include <cmath>
#include <cstring>
#include <map>

#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rosbag/bag_reader.h"
#include "geometry/rosbag2/cdr.h"
#include "geometry/rosbag2/mcap.h"
#include "geometry/rosbag2/rosbag2.h"

namespace p4d::rosbag_internal {
namespace {

class Ros2Message : public BagMessage {
 public:
  Ros2Message(const rosbag2::RawMessage& m, const std::string& datatype)
      : m_(m), datatype_(datatype), where_(*m.file + ": " + m.topic->name) {}
  const std::string& topic() const override { return m_.topic->name; }
  const std::string& datatype() const override { return datatype_; }
  int64_t recorded_ns() const override { return m_.log_time_ns; }

  rosmsg::Image Image() const override {
    Expect("sensor_msgs/Image");
    return rosbag2::DecodeImage(m_.data, m_.size, where_);
  }
  rosmsg::CompressedImage CompressedImage() const override {
    Expect("sensor_msgs/CompressedImage");
    return rosbag2::DecodeCompressedImage(m_.data, m_.size, where_);
  }
  rosmsg::CameraInfo CameraInfo() const override {
    Expect("sensor_msgs/CameraInfo");
    return rosbag2::DecodeCameraInfo(m_.data, m_.size, where_);
  }
  rosmsg::TfMessage TfMessage() const override {
    Expect("tf2_msgs/TFMessage");
    return rosbag2::DecodeTfMessage(m_.data, m_.size, where_);
  }
  rosmsg::JointState JointState() const override {
    Expect("sensor_msgs/JointState");
    return rosbag2::DecodeJointState(m_.data, m_.size, where_);
  }
  rosmsg::Transform Transform() const override {
    Expect("geometry_msgs/Transform");
    return rosbag2::DecodeTransform(m_.data, m_.size, where_);
  }
  float Float32() const override {
    Expect("std_msgs/Float32");
    return rosbag2::DecodeFloat32(m_.data, m_.size, where_);
  }
  int64_t ImageStampNs() const override {
    if (datatype_ != "sensor_msgs/CompressedImage") Expect("sensor_msgs/Image");
    return rosbag2::DecodeHeaderStamp(m_.data, m_.size, where_);
  }

 private:
  void Expect(const char* type) const {
    if (datatype_ != type) {
      throw InputError(*m_.file, m_.topic->name, std::string("messages of type ") + type,
                       m_.topic->type.empty() ? "a channel without schema" : m_.topic->type);
    }
    if (m_.topic->serialization_format != "cdr") {
      throw InputError(*m_.file, m_.topic->name, "CDR messages (serialization_format cdr)",
                       "'" + m_.topic->serialization_format + "'");
    }
  }

  const rosbag2::RawMessage& m_;
  const std::string& datatype_;
  std::string where_;
};

class Ros2Reader : public BagReader {
 public:
  Ros2Reader(const std::string& path, bool skip_missing_splits) {
    rosbag2::OpenOptions options;
    options.skip_missing_files = skip_missing_splits;
    recording_ = rosbag2::Recording::Open(path, options);
    for (const rosbag2::TopicInfo& t : recording_->topics()) {
      topics_.push_back({t.name, rosbag2::RosTypeName(t.type)});
      datatypes_[t.name] = topics_.back().datatype;
    }
  }

  const std::vector<BagTopic>& topics() const override { return topics_; }
  const std::vector<std::string>& files() const override { return recording_->files(); }
  std::string FileOf(const std::string& topic) const override {
    for (const rosbag2::TopicInfo& t : recording_->topics()) {
      if (t.name == topic) return t.file;
    }
    return recording_->files().front();
  }

  void Read(const std::vector<std::string>& topics, const BagVisit& visit) const override {
    recording_->Read(topics, [&](const rosbag2::RawMessage& m) {
      return visit(Ros2Message(m, datatypes_.at(m.topic->name)));
    });
  }

  void ReadAt(const std::string& topic, int64_t recorded_ns, const BagVisit& visit) const override {
    recording_->ReadAt(topic, recorded_ns, [&](const rosbag2::RawMessage& m) {
      return visit(Ros2Message(m, datatypes_.at(m.topic->name)));
    });
  }

  std::string storage() const override { return "rosbag2 " + recording_->storage(); }
  std::vector<std::string> missing_files() const override { return recording_->missing_files(); }
  RecordingSummary Summary() const override {
    RecordingSummary s;
    s.storage = storage();
    s.compression = recording_->compression();
    s.files = recording_->files();
    s.missing = recording_->missing_files();
    for (const rosbag2::TopicInfo& t : recording_->topics()) s.topics.push_back({t.name, t.type, t.message_count});
    s.start_ns = recording_->start_ns();
    s.end_ns = recording_->end_ns();
    return s;
  }
  int64_t cut_short_bytes() const override { return recording_->cut_short_bytes(); }

 private:
  std::unique_ptr<rosbag2::Recording> recording_;
  std::vector<BagTopic> topics_;
  std::map<std::string, std::string> datatypes_;
};

}  // namespace

std::unique_ptr<BagReader> OpenRos2Recording(const std::string& path, bool skip_missing_splits) {
  return std::make_unique<Ros2Reader>(path, skip_missing_splits);
}

}  // namespace p4d::rosbag_internal

namespace p4d {

bool IsRos2Recording(const std::string& path) { return rosbag2::IsRecordingPath(path); }

void WriteRawRgbdMcap(const Episode& episode, int camera, int num_frames, const std::string& path,
                      const std::string& compression) {
  const std::vector<double> stamps_s = rosbag_internal::RawRecordingStampsS(episode, camera, num_frames);
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  const CameraIntrinsics& k = rig_camera.intrinsics;
  const std::string ns = "/" + rig_camera.name, frame_id = rig_camera.name + "_color_optical_frame";
  rosmsg::CameraInfo info;
  info.header.frame_id = frame_id;
  info.width = static_cast<uint32_t>(k.width);
  info.height = static_cast<uint32_t>(k.height);
  info.k = {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
  info.distortion_model = "plumb_bob";
  info.d.assign(k.distortion.begin(), k.distortion.end());
  // Stamps as WriteRawRgbdBag's (ros::Time's rounding of seconds to nanoseconds).
  constexpr int64_t kNsPerS = 1000000000;
  constexpr uint64_t kChunkBytes = 768 * 1024;  // rosbag2_storage_mcap's default chunk size
  const auto stamp_ns = [](double t) {
    const int64_t sec = static_cast<int64_t>(std::floor(t));
    return sec * kNsPerS + static_cast<int64_t>(std::round((t - sec) * 1e9));
  };
  rosbag2::McapWriter writer(path, compression, kChunkBytes);
  const uint16_t colour_info_channel =
      writer.AddChannel(ns + "/color/camera_info", "sensor_msgs/msg/CameraInfo", rosbag2::kCameraInfoDefinition);
  const uint16_t depth_info_channel = writer.AddChannel(ns + "/aligned_depth_to_color/camera_info",
                                                        "sensor_msgs/msg/CameraInfo", rosbag2::kCameraInfoDefinition);
  const uint16_t colour_channel =
      writer.AddChannel(ns + "/color/image_raw", "sensor_msgs/msg/Image", rosbag2::kImageDefinition);
  const uint16_t depth_channel =
      writer.AddChannel(ns + "/aligned_depth_to_color/image_raw", "sensor_msgs/msg/Image", rosbag2::kImageDefinition);
  for (int f = 0; f < num_frames; ++f) {
    const int64_t when = stamp_ns(stamps_s[f]);
    const RgbdFrame frame = LoadFrame(episode, camera, f);
    if (f == 0) {
      info.header.stamp_ns = when;
      writer.AddMessage(colour_info_channel, when, rosbag2::EncodeCameraInfo(info));
      writer.AddMessage(depth_info_channel, when, rosbag2::EncodeCameraInfo(info));
    }
    rosmsg::Image colour;
    colour.header = {when, frame_id};
    colour.width = static_cast<uint32_t>(frame.color.width);
    colour.height = static_cast<uint32_t>(frame.color.height);
    colour.encoding = "rgb8";
    colour.step = colour.width * 3;
    colour.data = frame.color.rgb;
    writer.AddMessage(colour_channel, when, rosbag2::EncodeImage(colour));
    rosmsg::Image depth;
    depth.header = colour.header;
    depth.width = static_cast<uint32_t>(frame.depth.width);
    depth.height = static_cast<uint32_t>(frame.depth.height);
    depth.encoding = "32FC1";
    depth.step = depth.width * sizeof(float);
    depth.data.resize(frame.depth.data.size() * sizeof(float));
    for (size_t i = 0; i < frame.depth.data.size(); ++i) {
      const float metres = static_cast<float>(frame.depth.data[i] * rig_camera.depth_scale_m);
      std::memcpy(depth.data.data() + i * sizeof(float), &metres, sizeof(float));  // little-endian CDR
    }
    writer.AddMessage(depth_channel, when, rosbag2::EncodeImage(depth));
  }
  writer.Close();
}

}  // namespace p4d
