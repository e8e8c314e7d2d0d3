// ROS 2 recordings (rosbag2, `ros2 bag record`): a folder of metadata.yaml and its files, or one .mcap / .db3 file
// (docs/formats.md, "ROS 2 recordings"). Storage: MCAP (mcap.h) or sqlite3 (.db3: tables topics and messages, with
// or without the schema and metadata tables of newer distributions). Per-message compression (metadata.yaml's
// compression_mode MESSAGE: each message's CDR a zstd frame) and per-file compression (mode FILE: FILE.mcap.zstd,
// FILE.db3.zstd) are undone here. Messages stay CDR (cdr.h decodes them). The one library of P4D that links
// libzstd, liblz4, zlib and libsqlite3 (PRIVATE).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace p4d::rosbag2 {

struct OpenOptions {
  // Split recordings: a file metadata.yaml lists that is missing is skipped (counted in missing_files) instead of
  // refused.
  bool skip_missing_files = false;
};

struct TopicInfo {
  std::string name;                  // "/camera/camera/color/image_raw"
  std::string type;                  // as written: "sensor_msgs/msg/Image" (or "sensor_msgs/Image")
  std::string serialization_format;  // "cdr"
  int64_t message_count = 0;         // over every file read
  std::string file;                  // the first file that holds the topic (for messages naming it)
};

// One message of a recording: the CDR bytes (decompressed when the recording compresses messages).
struct RawMessage {
  const TopicInfo* topic = nullptr;
  int64_t log_time_ns = 0;  // the time the recorder received it
  const uint8_t* data = nullptr;
  size_t size = 0;
  const std::string* file = nullptr;  // the file it is in
};

// Visits a message; returns false to stop.
using MessageVisit = std::function<bool(const RawMessage&)>;

class Recording {
 public:
  virtual ~Recording() = default;

  // A folder holding metadata.yaml, a .mcap or a .db3 file (a .mcap.zstd / .db3.zstd of FILE compression). Its
  // files are read in the order metadata.yaml lists them. InputError naming the file: no such file, a missing split
  // (unless options.skip_missing_files), a storage other than mcap and sqlite3, a damaged file.
  static std::unique_ptr<Recording> Open(const std::string& path, const OpenOptions& options = {});

  virtual const std::string& path() const = 0;
  virtual const std::string& storage() const = 0;  // "mcap" or "sqlite3"
  virtual const std::vector<TopicInfo>& topics() const = 0;
  virtual const std::vector<std::string>& files() const = 0;  // the files read
  virtual const std::vector<std::string>& missing_files() const = 0;  // splits skipped (skip_missing_files)
  virtual std::string compression() const = 0;  // "", "zstd MESSAGE", "zstd FILE", "mcap chunks: zstd, lz4"
  virtual int64_t start_ns() const = 0;         // the first and last log times (0 when there are no messages)
  virtual int64_t end_ns() const = 0;
  virtual int64_t cut_short_bytes() const = 0;  // MCAP files without summary that end inside a record (mcap.h)

  // Visits the messages of `topics` file by file, in each file's order.
  virtual void Read(const std::vector<std::string>& topics, const MessageVisit& visit) const = 0;
  // Visits the messages of `topic` logged at `log_time_ns`.
  virtual void ReadAt(const std::string& topic, int64_t log_time_ns, const MessageVisit& visit) const = 0;
};

// Whether `path` names a ROS 2 recording: a folder with metadata.yaml, a .mcap or .db3 file (or their .zstd).
bool IsRecordingPath(const std::string& path);

// A ROS 2 type name in ROS 1's spelling, as P4D's layouts name types: "sensor_msgs/msg/Image" -> "sensor_msgs/Image"
// (names written without "/msg/" stay as they are).
std::string RosTypeName(const std::string& type);

}  // namespace p4d::rosbag2
