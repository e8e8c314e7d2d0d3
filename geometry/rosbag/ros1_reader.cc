// ROS 1 bags behind BagReader (bag_reader.h): rosbag_storage reads them, sensor_msgs / tf2_msgs types decode the
// messages, which are moved into the plain structs of ros_messages.h.
#include <filesystem>
#include <map>
#include <set>

#include <console_bridge/console.h>
#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float32.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>

#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rosbag/bag_reader.h"
#include "geometry/rosbag2/rosbag2.h"

namespace p4d::rosbag_internal {
namespace fs = std::filesystem;
namespace {

constexpr int64_t kNsPerS = 1000000000;

int64_t Ns(const ros::Time& t) { return int64_t{t.sec} * kNsPerS + t.nsec; }

rosmsg::Header HeaderOf(const std_msgs::Header& h) { return {Ns(h.stamp), h.frame_id}; }

rosmsg::Transform TransformOf(const geometry_msgs::Transform& t) {
  rosmsg::Transform out;
  out.translation = {t.translation.x, t.translation.y, t.translation.z};
  out.rotation_xyzw = {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
  return out;
}

class Ros1Reader;

class Ros1Message : public BagMessage {
 public:
  Ros1Message(const rosbag::MessageInstance& m, const Ros1Reader& reader)
      : m_(m), reader_(reader), topic_(m.getTopic()), datatype_(m.getDataType()) {}
  const std::string& topic() const override { return topic_; }
  const std::string& datatype() const override { return datatype_; }
  int64_t recorded_ns() const override { return Ns(m_.getTime()); }

  rosmsg::Image Image() const override {
    const auto m = Instantiate<sensor_msgs::Image>();
    rosmsg::Image out;
    out.header = HeaderOf(m->header);
    out.height = m->height;
    out.width = m->width;
    out.encoding = m->encoding;
    out.is_bigendian = m->is_bigendian != 0;
    out.step = m->step;
    out.data = std::move(m->data);
    return out;
  }
  rosmsg::CompressedImage CompressedImage() const override {
    const auto m = Instantiate<sensor_msgs::CompressedImage>();
    return {HeaderOf(m->header), m->format, std::move(m->data)};
  }
  rosmsg::CameraInfo CameraInfo() const override {
    const auto m = Instantiate<sensor_msgs::CameraInfo>();
    rosmsg::CameraInfo out;
    out.header = HeaderOf(m->header);
    out.height = m->height;
    out.width = m->width;
    out.distortion_model = m->distortion_model;
    out.d = m->D;
    std::copy(m->K.begin(), m->K.end(), out.k.begin());
    return out;
  }
  rosmsg::TfMessage TfMessage() const override {
    const auto m = Instantiate<tf2_msgs::TFMessage>();
    rosmsg::TfMessage out;
    for (const geometry_msgs::TransformStamped& t : m->transforms) {
      out.transforms.push_back({HeaderOf(t.header), t.child_frame_id, TransformOf(t.transform)});
    }
    return out;
  }
  rosmsg::JointState JointState() const override {
    const auto m = Instantiate<sensor_msgs::JointState>();
    return {HeaderOf(m->header), m->name, m->position, m->velocity, m->effort};
  }
  rosmsg::Transform Transform() const override { return TransformOf(*Instantiate<geometry_msgs::Transform>()); }
  float Float32() const override { return Instantiate<std_msgs::Float32>()->data; }
  int64_t ImageStampNs() const override {
    if (datatype_ == "sensor_msgs/CompressedImage") return Ns(Instantiate<sensor_msgs::CompressedImage>()->header.stamp);
    return Ns(Instantiate<sensor_msgs::Image>()->header.stamp);
  }

 private:
  // The message, turning the bag library's errors (a truncated chunk, a wrong type) into InputErrors.
  template <typename Message>
  boost::shared_ptr<Message> Instantiate() const;

  const rosbag::MessageInstance& m_;
  const Ros1Reader& reader_;
  const std::string& topic_;
  const std::string& datatype_;
};

class Ros1Reader : public BagReader {
 public:
  explicit Ros1Reader(const std::vector<std::string>& paths) {
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // rosbag_storage logs through it
    std::set<std::string> seen;
    for (const std::string& path : paths) {
      if (!fs::is_regular_file(path)) throw InputError(path, "bag", "an existing ROS 1 bag file", "no such file");
      auto bag = std::make_unique<rosbag::Bag>();
      try {
        bag->open(path, rosbag::bagmode::Read);
      } catch (const rosbag::BagUnindexedException&) {
        throw InputError(path, "bag", "an indexed bag",
                         "an unindexed bag (a recording cut short: run rosbag reindex)");
      } catch (const rosbag::BagException& e) {
        throw InputError(path, "bag", "a complete ROS 1 bag (format 2.0)", e.what());
      }
      rosbag::View view(*bag);
      for (const rosbag::ConnectionInfo* connection : view.getConnections()) {
        if (!seen.insert(connection->topic).second) continue;
        topics_.push_back({connection->topic, connection->datatype});
        bag_of_topic_[connection->topic] = path;
      }
      if (view.size() > 0) {
        const int64_t begin = Ns(view.getBeginTime()), end = Ns(view.getEndTime());
        start_ns_ = start_ns_ == 0 ? begin : std::min(start_ns_, begin);
        end_ns_ = std::max(end_ns_, end);
      }
      bags_.push_back(std::move(bag));
      paths_.push_back(path);
    }
  }

  const std::vector<BagTopic>& topics() const override { return topics_; }
  const std::vector<std::string>& files() const override { return paths_; }
  std::string FileOf(const std::string& topic) const override {
    const auto it = bag_of_topic_.find(topic);
    return it != bag_of_topic_.end() ? it->second : paths_.front();
  }

  void Read(const std::vector<std::string>& topics, const BagVisit& visit) const override {
    rosbag::View view;
    for (const auto& bag : bags_) view.addQuery(*bag, rosbag::TopicQuery(topics));
    Visit(view, visit);
  }

  void ReadAt(const std::string& topic, int64_t recorded_ns, const BagVisit& visit) const override {
    const ros::Time at(static_cast<uint32_t>(recorded_ns / kNsPerS), static_cast<uint32_t>(recorded_ns % kNsPerS));
    rosbag::View view;
    for (const auto& bag : bags_) view.addQuery(*bag, rosbag::TopicQuery(topic), at, at);
    Visit(view, visit);
  }

  std::string storage() const override { return "ROS 1 bag"; }
  RecordingSummary Summary() const override {
    RecordingSummary s;
    s.storage = storage();
    s.files = paths_;
    std::map<std::string, int64_t> counts;  // from the bags' indexes: no message is read
    for (const auto& bag : bags_) {
      rosbag::View view(*bag);
      for (const rosbag::MessageInstance& m : view) ++counts[m.getTopic()];
    }
    for (const BagTopic& t : topics_) s.topics.push_back({t.topic, t.datatype, counts[t.topic]});
    s.start_ns = start_ns_;
    s.end_ns = end_ns_;
    return s;
  }

 private:
  void Visit(rosbag::View& view, const BagVisit& visit) const {
    try {
      for (const rosbag::MessageInstance& m : view) {
        if (!visit(Ros1Message(m, *this))) return;
      }
    } catch (const rosbag::BagException& e) {  // a chunk that cannot be read
      throw InputError(paths_.front(), "bag", "readable chunks", e.what());
    }
  }

  std::vector<std::unique_ptr<rosbag::Bag>> bags_;
  std::vector<std::string> paths_;
  std::vector<BagTopic> topics_;
  std::map<std::string, std::string> bag_of_topic_;
  int64_t start_ns_ = 0, end_ns_ = 0;
};

template <typename Message>
boost::shared_ptr<Message> Ros1Message::Instantiate() const {
  const std::string file = reader_.FileOf(topic_);
  try {
    boost::shared_ptr<Message> message = m_.instantiate<Message>();
    if (!message) {
      throw InputError(file, topic_,
                       "messages of type " + std::string(ros::message_traits::DataType<Message>::value()), datatype_);
    }
    return message;
  } catch (const rosbag::BagException& e) {
    throw InputError(file, topic_, "readable messages", e.what());
  } catch (const ros::Exception& e) {
    throw InputError(file, topic_, "readable messages", e.what());
  }
}

}  // namespace

std::unique_ptr<BagReader> OpenRos1Bags(const std::vector<std::string>& paths) {
  return std::make_unique<Ros1Reader>(paths);
}

std::unique_ptr<BagReader> OpenBagReader(const std::vector<std::string>& paths, bool skip_missing_splits) {
  if (paths.empty()) throw InputError("import rosbag: expected at least one BAG, found none");
  size_t ros2 = 0;
  for (const std::string& path : paths) ros2 += rosbag2::IsRecordingPath(path);
  if (ros2 == 0) return OpenRos1Bags(paths);
  if (paths.size() > 1) {
    throw InputError(paths[ros2 == paths.size() ? 1 : 0], "recording",
                     "one ROS 2 recording (a rosbag2 folder holds its splits) or ROS 1 bags",
                     std::to_string(paths.size()) + " paths, " + std::to_string(ros2) + " of them ROS 2");
  }
  return OpenRos2Recording(paths[0], skip_missing_splits);
}

std::vector<double> RawRecordingStampsS(const Episode& episode, int camera, int num_frames) {
  if (camera < 0 || camera >= episode.num_cameras()) {
    throw InputError(episode.path, "camera", "one of its " + std::to_string(episode.num_cameras()) + " cameras",
                     std::to_string(camera));
  }
  if (num_frames < 1 || num_frames > episode.num_frames()) {
    throw InputError(episode.path, "frames", "1 to its " + std::to_string(episode.num_frames()) + " frames",
                     std::to_string(num_frames));
  }
  constexpr double kEpochS = 1.7e9, kFps = 30;
  constexpr double kNearZeroS = 1e6;  // stamps from under this (episode clocks from 0) are moved after kEpochS
  const bool timed = static_cast<int>(episode.timestamps_s.size()) >= num_frames;
  const double offset_s = timed && episode.timestamps_s[0] >= kNearZeroS ? 0 : kEpochS;
  std::vector<double> stamps_s;
  for (int f = 0; f < num_frames; ++f) stamps_s.push_back(offset_s + (timed ? episode.timestamps_s[f] : f / kFps));
  return stamps_s;
}

}  // namespace p4d::rosbag_internal

namespace p4d {

void WriteRawRgbdBag(const Episode& episode, int camera, int num_frames, const std::string& path) {
  const std::vector<double> stamps_s = rosbag_internal::RawRecordingStampsS(episode, camera, num_frames);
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
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Write);
    for (int f = 0; f < num_frames; ++f) {
      const ros::Time when(stamps_s[f]);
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
