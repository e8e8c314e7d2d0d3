// rosbag2 folders and files: metadata.yaml with several splits (a missing split named, or skipped when asked),
// per-message zstd compression, FILE compression, sqlite3 .db3 with and without the schema table, a .db3 without
// its topics table, type names with and without "/msg/".
#include "geometry/rosbag2/rosbag2.h"

#include <sqlite3.h>
#include <zstd.h>

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"
#include "geometry/rosbag2/cdr.h"
#include "geometry/rosbag2/mcap.h"

namespace p4d::rosbag2 {
namespace {

namespace fs = std::filesystem;
constexpr int64_t kFirstNs = 1700000000000000000LL;
constexpr int64_t kFrameNs = 33333333;
constexpr int kLevel = 3;

std::string Zstd(const std::string& bytes) {
  std::string out(ZSTD_compressBound(bytes.size()), '\0');
  out.resize(ZSTD_compress(out.data(), out.size(), bytes.data(), bytes.size(), kLevel));
  return out;
}

std::string Info(int64_t ns, uint32_t width) {
  rosmsg::CameraInfo info;
  info.header.stamp_ns = ns;
  info.width = width;
  info.height = 2;
  info.k[0] = 500;
  return EncodeCameraInfo(info);
}

// A split of `count` camera_info messages from frame `first` on topic /cam/color/camera_info.
void WriteSplit(const fs::path& path, int first, int count, bool compress_messages) {
  McapWriter w(path.string(), "", 1 << 20);
  const uint16_t c = w.AddChannel("/cam/color/camera_info", "sensor_msgs/msg/CameraInfo", kCameraInfoDefinition);
  for (int i = first; i < first + count; ++i) {
    const std::string cdr = Info(kFirstNs + i * kFrameNs, 100 + i);
    w.AddMessage(c, kFirstNs + i * kFrameNs, compress_messages ? Zstd(cdr) : cdr);
  }
  w.Close();
}

void WriteMetadata(const fs::path& dir, const std::string& storage, const std::vector<std::string>& files,
                   const std::string& mode) {
  std::string yaml = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: " + storage +
                     "\n  relative_file_paths:\n";
  for (const std::string& f : files) yaml += "    - " + f + "\n";
  yaml += "  compression_format: \"" + std::string(mode.empty() ? "" : "zstd") + "\"\n  compression_mode: \"" +
          mode + "\"\n";
  testing::WriteText(dir / "metadata.yaml", yaml);
}

std::vector<uint32_t> Widths(const Recording& r) {
  std::vector<uint32_t> widths;
  r.Read({"/cam/color/camera_info"}, [&](const RawMessage& m) {
    widths.push_back(DecodeCameraInfo(m.data, m.size, *m.file).width);
    return true;
  });
  return widths;
}

TEST(Rosbag2, SplitRecordingReadInTheOrderOfMetadata) {
  const fs::path dir = testing::TempDir() / "rec";
  fs::create_directories(dir);
  WriteSplit(dir / "rec_0.mcap", 0, 3, false);
  WriteSplit(dir / "rec_1.mcap", 3, 2, false);
  WriteMetadata(dir, "mcap", {"rec_0.mcap", "rec_1.mcap"}, "");
  EXPECT_TRUE(IsRecordingPath(dir.string()));
  const auto r = Recording::Open(dir.string());
  EXPECT_EQ(r->storage(), "mcap");
  ASSERT_EQ(r->files().size(), 2u);
  ASSERT_EQ(r->topics().size(), 1u);
  EXPECT_EQ(r->topics()[0].message_count, 5);
  EXPECT_EQ(r->topics()[0].type, "sensor_msgs/msg/CameraInfo");
  EXPECT_EQ(r->start_ns(), kFirstNs);
  EXPECT_EQ(r->end_ns(), kFirstNs + 4 * kFrameNs);
  EXPECT_EQ(Widths(*r), (std::vector<uint32_t>{100, 101, 102, 103, 104}));
  std::vector<uint32_t> at;
  r->ReadAt("/cam/color/camera_info", kFirstNs + 3 * kFrameNs, [&](const RawMessage& m) {
    at.push_back(DecodeCameraInfo(m.data, m.size, "x").width);
    EXPECT_EQ(*m.file, (dir / "rec_1.mcap").string());
    return true;
  });
  EXPECT_EQ(at, std::vector<uint32_t>{103});
}

TEST(Rosbag2, MissingSplitIsNamedOrSkippedWhenAsked) {
  const fs::path dir = testing::TempDir() / "rec";
  fs::create_directories(dir);
  WriteSplit(dir / "rec_0.mcap", 0, 3, false);
  WriteMetadata(dir, "mcap", {"rec_0.mcap", "rec_1.mcap"}, "");
  EXPECT_INPUT_ERROR(Recording::Open(dir.string()), "metadata.yaml: relative_file_paths: expected every split");
  EXPECT_INPUT_ERROR(Recording::Open(dir.string()), "no file 'rec_1.mcap'");
  OpenOptions skip;
  skip.skip_missing_files = true;
  const auto r = Recording::Open(dir.string(), skip);
  EXPECT_EQ(r->missing_files(), std::vector<std::string>{(dir / "rec_1.mcap").string()});
  EXPECT_EQ(Widths(*r).size(), 3u);
}

TEST(Rosbag2, PerMessageAndPerFileCompression) {
  const fs::path dir = testing::TempDir() / "msg";
  fs::create_directories(dir);
  WriteSplit(dir / "msg_0.mcap", 0, 4, true);
  WriteMetadata(dir, "mcap", {"msg_0.mcap"}, "MESSAGE");
  const auto r = Recording::Open(dir.string());
  EXPECT_EQ(Widths(*r), (std::vector<uint32_t>{100, 101, 102, 103}));
  EXPECT_EQ(r->compression().substr(0, 12), "zstd MESSAGE");
  // The same file opened alone takes its folder's metadata.yaml.
  EXPECT_EQ(Widths(*Recording::Open((dir / "msg_0.mcap").string())).size(), 4u);

  const fs::path file_dir = testing::TempDir() / "file";
  fs::create_directories(file_dir);
  WriteSplit(file_dir / "plain.mcap", 0, 2, false);
  WriteFileAtomically((file_dir / "f_0.mcap.zstd").string(), Zstd(ReadFileToString((file_dir / "plain.mcap").string())));
  fs::remove(file_dir / "plain.mcap");
  WriteMetadata(file_dir, "mcap", {"f_0.mcap.zstd"}, "FILE");
  EXPECT_EQ(Widths(*Recording::Open(file_dir.string())), (std::vector<uint32_t>{100, 101}));
}

void Exec(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
}

// A .db3 as rosbag2 writes it (Foxy without the schema table, Humble with it).
void WriteDb3(const fs::path& path, bool schema_table, const std::string& type) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.string().c_str(), &db), SQLITE_OK);
  Exec(db,
       "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
       "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
       "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
       "data BLOB NOT NULL);"
       "INSERT INTO topics VALUES(1, '/cam/color/camera_info', '" + type + "', 'cdr', '');"
       "INSERT INTO topics VALUES(2, '/other', 'std_msgs/msg/String', 'cdr', '');");
  if (schema_table) Exec(db, "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);");
  sqlite3_stmt* insert = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES(1, ?, ?)", -1, &insert,
                               nullptr),
            SQLITE_OK);
  for (int i = 0; i < 3; ++i) {
    const std::string cdr = Info(kFirstNs + i * kFrameNs, 200 + i);
    sqlite3_bind_int64(insert, 1, kFirstNs + i * kFrameNs);
    sqlite3_bind_blob(insert, 2, cdr.data(), static_cast<int>(cdr.size()), SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(insert), SQLITE_DONE);
    sqlite3_reset(insert);
  }
  sqlite3_finalize(insert);
  sqlite3_close(db);
}

TEST(Rosbag2, Db3WithAndWithoutSchemaTable) {
  const fs::path dir = testing::TempDir();
  for (const bool schema : {true, false}) {
    const fs::path path = dir / (schema ? "humble.db3" : "foxy.db3");
    WriteDb3(path, schema, schema ? "sensor_msgs/msg/CameraInfo" : "sensor_msgs/CameraInfo");
    const auto r = Recording::Open(path.string());
    EXPECT_EQ(r->storage(), "sqlite3");
    ASSERT_EQ(r->topics().size(), 2u);
    EXPECT_EQ(RosTypeName(r->topics()[0].type), "sensor_msgs/CameraInfo");
    EXPECT_EQ(r->topics()[0].message_count, 3);
    EXPECT_EQ(r->topics()[1].message_count, 0);
    EXPECT_EQ(r->end_ns() - r->start_ns(), 2 * kFrameNs);
    EXPECT_EQ(Widths(*r), (std::vector<uint32_t>{200, 201, 202}));
    std::vector<uint32_t> at;
    r->ReadAt("/cam/color/camera_info", kFirstNs + kFrameNs, [&](const RawMessage& m) {
      at.push_back(DecodeCameraInfo(m.data, m.size, "x").width);
      return true;
    });
    EXPECT_EQ(at, std::vector<uint32_t>{201});
  }
}

TEST(Rosbag2, Db3WithoutTopicsTableOrNotADatabase) {
  const fs::path dir = testing::TempDir();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "bad.db3").string().c_str(), &db), SQLITE_OK);
  Exec(db, "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);");
  sqlite3_close(db);
  EXPECT_INPUT_ERROR(Recording::Open((dir / "bad.db3").string()), "bad.db3: table topics: expected a rosbag2 .db3");
  testing::WriteText(dir / "text.db3", "not a database, just text that is long enough to be a header .........");
  EXPECT_INPUT_ERROR(Recording::Open((dir / "text.db3").string()), "text.db3: sqlite3");
}

TEST(Rosbag2, TypeNamesAndPaths) {
  EXPECT_EQ(RosTypeName("sensor_msgs/msg/Image"), "sensor_msgs/Image");
  EXPECT_EQ(RosTypeName("sensor_msgs/Image"), "sensor_msgs/Image");
  EXPECT_EQ(RosTypeName("tf2_msgs/msg/TFMessage"), "tf2_msgs/TFMessage");
  EXPECT_TRUE(IsRecordingPath("x.mcap"));
  EXPECT_TRUE(IsRecordingPath("x_0.db3.zstd"));
  EXPECT_FALSE(IsRecordingPath("x.bag"));
  const fs::path dir = testing::TempDir();
  EXPECT_FALSE(IsRecordingPath(dir.string()));
  EXPECT_INPUT_ERROR(Recording::Open(dir.string()), "no metadata.yaml");
}

}  // namespace
}  // namespace p4d::rosbag2
