// The MCAP reader on files of the MCAP writer: chunks uncompressed, zstd and lz4, with and without summary (the
// linear scan), random access by log time, and damaged files (a CRC mismatch naming the topic, a channel without its
// schema, a file cut short inside a chunk).
#include "geometry/rosbag2/mcap.h"

#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d::rosbag2 {
namespace {

namespace fs = std::filesystem;
constexpr int kMessages = 40;
constexpr uint64_t kStartNs = 1700000000000000000ULL;
constexpr uint64_t kPeriodNs = 33333333;
constexpr uint64_t kChunkBytes = 1000;  // a few messages per chunk

std::string Payload(int i) { return "PAYLOAD-" + std::to_string(i) + std::string(100, static_cast<char>('a' + i % 26)); }

// Two channels: /a gets every message, /b every fourth.
std::string Write(const fs::path& dir, const std::string& compression, bool summary) {
  const std::string path = (dir / ("r_" + compression + (summary ? "" : "_nosummary") + ".mcap")).string();
  McapWriter w(path, compression, kChunkBytes, summary);
  const uint16_t a = w.AddChannel("/a", "sensor_msgs/msg/Image", "uint8 x\n");
  const uint16_t b = w.AddChannel("/b", "sensor_msgs/msg/CameraInfo", "uint8 y\n");
  for (int i = 0; i < kMessages; ++i) {
    w.AddMessage(a, kStartNs + i * kPeriodNs, Payload(i));
    if (i % 4 == 0) w.AddMessage(b, kStartNs + i * kPeriodNs + 1, "B" + std::to_string(i));
  }
  w.Close();
  return path;
}

std::vector<std::string> ReadAll(const McapReader& r, uint16_t channel) {
  std::vector<std::string> out;
  r.Read({channel}, [&](const McapMessage& m) {
    out.emplace_back(reinterpret_cast<const char*>(m.data), m.size);
    return true;
  });
  return out;
}

TEST(Mcap, EveryCompressionWithAndWithoutSummaryReadsTheSameMessages) {
  const fs::path dir = testing::TempDir();
  for (const std::string compression : {"", "zstd", "lz4"}) {
    for (const bool summary : {true, false}) {
      SCOPED_TRACE(compression + (summary ? " summary" : " no summary"));
      const McapReader r(Write(dir, compression, summary));
      EXPECT_EQ(r.indexed(), summary);
      ASSERT_EQ(r.channels().size(), 2u);
      EXPECT_EQ(r.channels().at(1).topic, "/a");
      EXPECT_EQ(r.channels().at(2).schema_name, "sensor_msgs/msg/CameraInfo");
      EXPECT_EQ(r.channels().at(2).schema_encoding, "ros2msg");
      EXPECT_EQ(r.channels().at(1).message_encoding, "cdr");
      EXPECT_EQ(r.message_counts().at(1), 40u);
      EXPECT_EQ(r.message_counts().at(2), 10u);
      EXPECT_EQ(r.start_ns(), kStartNs);
      EXPECT_EQ(r.end_ns(), kStartNs + 39 * kPeriodNs);
      EXPECT_EQ(r.cut_short_bytes(), 0u);
      const std::vector<std::string> a = ReadAll(r, 1);
      ASSERT_EQ(a.size(), 40u);
      EXPECT_EQ(a[0], Payload(0));
      EXPECT_EQ(a[39], Payload(39));
      const std::vector<std::string> b = ReadAll(r, 2);
      ASSERT_EQ(b.size(), 10u);
      EXPECT_EQ(b[9], "B36");
      std::vector<std::string> at;
      r.ReadAt(1, kStartNs + 17 * kPeriodNs, [&](const McapMessage& m) {
        at.emplace_back(reinterpret_cast<const char*>(m.data), m.size);
        return true;
      });
      EXPECT_EQ(at, std::vector<std::string>{Payload(17)});
    }
  }
}

TEST(Mcap, DamagedChunkIsACrcMismatchNamingFileAndTopics) {
  const fs::path dir = testing::TempDir();
  const std::string path = Write(dir, "", true);
  std::string bytes = ReadFileToString(path);
  const size_t at = bytes.find(Payload(5));
  ASSERT_NE(at, std::string::npos);
  bytes[at + 20] ^= 1;
  WriteFileAtomically(path, bytes);
  const McapReader r(path);  // the summary is intact; the chunk is checked when read
  EXPECT_INPUT_ERROR(ReadAll(r, 1), "uncompressed_crc");
  EXPECT_INPUT_ERROR(ReadAll(r, 1), "; topics /a, /b)");
  EXPECT_INPUT_ERROR(ReadAll(r, 1), path + ": chunk 1 (byte ");
}

TEST(Mcap, DamagedSummaryIsRefusedAtOpen) {
  const fs::path dir = testing::TempDir();
  const std::string path = Write(dir, "zstd", true);
  std::string bytes = ReadFileToString(path);
  bytes[bytes.size() - 60] ^= 1;  // inside the summary's chunk indexes
  WriteFileAtomically(path, bytes);
  EXPECT_INPUT_ERROR(McapReader{path}, "summary_crc");
}

TEST(Mcap, ChannelWithoutItsSchemaIsAnUnknownSchema) {
  const fs::path dir = testing::TempDir();
  const std::string path = Write(dir, "", false);
  std::string bytes = ReadFileToString(path);
  // Channel content: id (2), schema_id (2), topic length (4), topic: "/b" is channel 2 of schema 2.
  const size_t topic = bytes.find(std::string("\x02\x00\x00\x00/b", 6));
  ASSERT_NE(topic, std::string::npos);
  bytes[topic - 2] = 9;
  WriteFileAtomically(path, bytes);
  EXPECT_INPUT_ERROR(McapReader{path}, path + ": /b: expected a channel whose schema 9 is in the file");
}

TEST(Mcap, RecordingCutShortKeepsItsCompleteChunks) {
  const fs::path dir = testing::TempDir();
  const std::string path = Write(dir, "zstd", true);
  std::string bytes = ReadFileToString(path);
  bytes.resize(bytes.size() / 2);  // no footer: a linear scan, the last chunk cut
  WriteFileAtomically(path, bytes);
  const McapReader r(path);
  EXPECT_FALSE(r.indexed());
  EXPECT_GT(r.cut_short_bytes(), 0u);
  const std::vector<std::string> a = ReadAll(r, 1);
  ASSERT_GT(a.size(), 5u);
  ASSERT_LT(a.size(), 40u);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], Payload(static_cast<int>(i)));
  EXPECT_EQ(r.message_counts().at(1), a.size());
}

TEST(Mcap, NotAnMcapFile) {
  const fs::path dir = testing::TempDir();
  testing::WriteText(dir / "x.mcap", "#ROSBAG V2.0\n and more bytes");
  EXPECT_INPUT_ERROR(McapReader{(dir / "x.mcap").string()}, "expected an MCAP file");
  EXPECT_INPUT_ERROR(McapReader{(dir / "none.mcap").string()}, "none.mcap: file");
}

TEST(Mcap, Crc32OfTheCheckString) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc32(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0xCBF43926u);
}

}  // namespace
}  // namespace p4d::rosbag2
