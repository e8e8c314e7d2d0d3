// The recordings the importer reads, behind one interface (internal to p4d_rosbag): ROS 1 bags through
// rosbag_storage (ros1_reader.cc) and ROS 2 recordings through p4d_rosbag2 (ros2_reader.cc). Messages decode to
// the plain structs of geometry/rosbag2/ros_messages.h, so that layouts, pairing, registration, poses and resume
// (rosbag_import.cc) are one code path for both.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "geometry/rosbag/rosbag_import.h"
#include "geometry/rosbag2/ros_messages.h"

namespace p4d::rosbag_internal {

// One message of a recording. The decoders throw InputError naming the file and topic for a message of another
// type or one that does not decode.
class BagMessage {
 public:
  virtual ~BagMessage() = default;
  virtual const std::string& topic() const = 0;
  virtual const std::string& datatype() const = 0;  // in ROS 1's spelling: "sensor_msgs/Image"
  virtual int64_t recorded_ns() const = 0;          // the recorder's time (ROS 1 bag time, ROS 2 log time)
  virtual rosmsg::Image Image() const = 0;
  virtual rosmsg::CompressedImage CompressedImage() const = 0;
  virtual rosmsg::CameraInfo CameraInfo() const = 0;
  virtual rosmsg::TfMessage TfMessage() const = 0;
  virtual rosmsg::JointState JointState() const = 0;
  virtual rosmsg::Transform Transform() const = 0;  // geometry_msgs/Transform (RealSense Viewer extrinsics)
  virtual float Float32() const = 0;                // std_msgs/Float32 (RealSense Viewer options)
  virtual int64_t ImageStampNs() const = 0;         // the header stamp of an Image or CompressedImage
};

// Visits a message; returns false to stop.
using BagVisit = std::function<bool(const BagMessage&)>;

// What `p4d info` shows of a recording that is no episode (like `ros2 bag info`).
struct RecordingSummary {
  std::string storage;  // "ROS 1 bag", "rosbag2 mcap", "rosbag2 sqlite3"
  std::string compression;
  std::vector<std::string> files;
  std::vector<std::string> missing;  // splits metadata.yaml lists that are not there
  struct Topic {
    std::string name, type;
    int64_t messages = 0;
  };
  std::vector<Topic> topics;
  int64_t start_ns = 0, end_ns = 0;
};

class BagReader {
 public:
  virtual ~BagReader() = default;
  virtual const std::vector<BagTopic>& topics() const = 0;    // datatypes in ROS 1's spelling
  virtual const std::vector<std::string>& files() const = 0;  // every file read (ROS 2: each split)
  virtual std::string FileOf(const std::string& topic) const = 0;  // the file holding it, for messages
  // Visits the messages of `topics` (ROS 1: in time order over the bags; ROS 2: file by file in recorded order).
  virtual void Read(const std::vector<std::string>& topics, const BagVisit& visit) const = 0;
  // Visits the messages of `topic` recorded at `recorded_ns`.
  virtual void ReadAt(const std::string& topic, int64_t recorded_ns, const BagVisit& visit) const = 0;
  virtual std::string storage() const = 0;  // RecordingSummary::storage
  virtual std::vector<std::string> missing_files() const { return {}; }  // ROS 2 splits skipped
  virtual RecordingSummary Summary() const = 0;  // ROS 1: counts messages over the bags' indexes
  // Bytes at the end of a recording cut short inside a record (ROS 2 MCAP without summary; its messages lost).
  virtual int64_t cut_short_bytes() const { return 0; }
};

// ROS 1 bags, read as one recording: InputError naming the bag for a missing, unindexed or damaged one.
std::unique_ptr<BagReader> OpenRos1Bags(const std::vector<std::string>& paths);
// A ROS 2 recording (geometry/rosbag2/rosbag2.h).
std::unique_ptr<BagReader> OpenRos2Recording(const std::string& path, bool skip_missing_splits);
// Either, by the paths: one ROS 2 recording (a folder with metadata.yaml, .mcap, .db3) or ROS 1 bags.
std::unique_ptr<BagReader> OpenBagReader(const std::vector<std::string>& paths, bool skip_missing_splits);

// The raw recordings of WriteRawRgbdBag and WriteRawRgbdMcap (rosbag_import.h): InputError for a camera or frame
// count `episode` lacks; else each of the first `num_frames` frames' header stamp, seconds: the episode's, after
// 1.7e9 s when they start near 0 (ROS times are positive), or 30 fps from 1.7e9 s when it has no timestamps.
std::vector<double> RawRecordingStampsS(const Episode& episode, int camera, int num_frames);

}  // namespace p4d::rosbag_internal
