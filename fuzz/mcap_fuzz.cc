// Fuzzes the ROS 2 recording reader (geometry/rosbag2/): the bytes as an .mcap file opened as a recording (magic,
// footer and summary or the linear scan, chunks in zstd / lz4 with their CRCs), every message read and decoded as
// each message type P4D reads (CDR of Image, CompressedImage, CameraInfo, TFMessage, JointState).
#include <string>

#include "fuzz/fuzz_util.h"
#include "geometry/rosbag2/cdr.h"
#include "geometry/rosbag2/rosbag2.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = p4d::fuzz::WriteInput("recording.mcap", data, size);
  p4d::fuzz::ExpectOnlyInputErrors([&] {
    const auto recording = p4d::rosbag2::Recording::Open(path);
    std::vector<std::string> topics;
    for (const p4d::rosbag2::TopicInfo& t : recording->topics()) topics.push_back(t.name);
    recording->Read(topics, [&](const p4d::rosbag2::RawMessage& m) {
      using namespace p4d::rosbag2;
      for (int type = 0; type < 5; ++type) {
        p4d::fuzz::ExpectOnlyInputErrors([&] {
          if (type == 0) DecodeImage(m.data, m.size, "fuzz");
          if (type == 1) DecodeCompressedImage(m.data, m.size, "fuzz");
          if (type == 2) DecodeCameraInfo(m.data, m.size, "fuzz");
          if (type == 3) DecodeTfMessage(m.data, m.size, "fuzz");
          if (type == 4) DecodeJointState(m.data, m.size, "fuzz");
        });
      }
      recording->ReadAt(m.topic->name, m.log_time_ns, [](const RawMessage&) { return true; });
      return true;
    });
  });
  return 0;
}
