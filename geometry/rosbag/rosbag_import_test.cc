// p4d import rosbag's PNG level (issue 25): the option's Check, the level reaching the written files, the same
// pixels at every level and the same bytes on every run; on bags written by WriteRawRgbdBag from a bundled sample.
#include "geometry/rosbag/rosbag_import.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/test_util.h"
#include "geometry/episode.h"
#include "geometry/frame_name.h"
#include "geometry/image.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;
constexpr int kFrames = 3;

std::string Import(const std::string& bag, const fs::path& out, int png_compression) {
  RosbagImportInput input;
  input.bags = {bag};
  input.output = out.string();
  RosbagImportOptions options;
  options.png.png_compression = png_compression;
  const RosbagImportSummary summary = RunRosbagImport(input, options, nullptr);
  EXPECT_EQ(summary.frames, kFrames);
  return out.string();
}

std::string Bytes(const fs::path& path) { return ReadFileToString(path.string()); }

TEST(RosbagImportOptions, PngCompressionDefaultsFastAndIsChecked) {
  RosbagImportOptions options;
  EXPECT_EQ(options.png.png_compression, kPngCompressionDefault);
  EXPECT_NO_THROW(options.Check());
  options.png.png_compression = kPngCompressionSmallest;
  EXPECT_NO_THROW(options.Check());
  options.png.png_compression = 10;
  EXPECT_INPUT_ERROR(options.Check(), "RosbagImportOptions.png_compression = 10 (must be in [0, 9])");
  options.png.png_compression = -1;
  EXPECT_INPUT_ERROR(options.Check(), "RosbagImportOptions.png_compression = -1");
}

TEST(RosbagImport, PngLevelReachesTheFilesWithTheSamePixelsAndBytesPerRun) {
  const fs::path dir = testing::TempDir();
  const Episode sample = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  const std::string bag = (dir / "raw.bag").string();
  WriteRawRgbdBag(sample, 0, kFrames, bag);
  const std::string fast = Import(bag, dir / "fast", kPngCompressionDefault);
  const std::string again = Import(bag, dir / "again", kPngCompressionDefault);
  const std::string smallest = Import(bag, dir / "smallest", kPngCompressionSmallest);
  const std::string camera = sample.rig.cameras[0].name;
  for (int f = 0; f < kFrames; ++f) {
    const std::string name = FrameFileName(f);
    for (const char* kind : {"rgb", "depth"}) {
      const fs::path relative = fs::path(camera) / kind / name;
      // Rerun: byte-identical.
      EXPECT_EQ(Bytes(fs::path(fast) / relative), Bytes(fs::path(again) / relative)) << relative;
      // Another level: other bytes, the same pixels.
      EXPECT_NE(Bytes(fs::path(fast) / relative), Bytes(fs::path(smallest) / relative)) << relative;
    }
    const ColorImage colour = LoadColorImage((fs::path(fast) / camera / "rgb" / name).string());
    const DepthImage depth = LoadDepthImage((fs::path(fast) / camera / "depth" / name).string());
    EXPECT_EQ(colour.rgb, LoadColorImage((fs::path(smallest) / camera / "rgb" / name).string()).rgb);
    EXPECT_EQ(depth.data, LoadDepthImage((fs::path(smallest) / camera / "depth" / name).string()).data);
    // The colour is the sample's (raw rgb8 kept exactly); each file is the writer's at its level.
    EXPECT_EQ(colour.rgb, LoadFrameColor(sample, 0, f).rgb);
    SaveColorPng(colour, (dir / "c.png").string(), kPngCompressionSmallest);
    EXPECT_EQ(Bytes(dir / "c.png"), Bytes(fs::path(smallest) / camera / "rgb" / name));
    SaveDepthPng(depth, (dir / "d.png").string(), kPngCompressionFast);
    EXPECT_EQ(Bytes(dir / "d.png"), Bytes(fs::path(fast) / camera / "depth" / name));
  }
  fs::remove_all(dir);
}

TEST(RosbagImport, ResumesAtAnotherPngLevel) {
  // The level changes bytes, not pixels: it is not part of what a folder was imported from.
  const fs::path dir = testing::TempDir();
  const Episode sample = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  const std::string bag = (dir / "raw.bag").string();
  WriteRawRgbdBag(sample, 0, kFrames, bag);
  Import(bag, dir / "out", kPngCompressionSmallest);
  fs::remove(dir / "out" / "rig.yaml");
  EXPECT_NO_THROW(Import(bag, dir / "out", kPngCompressionDefault));
  fs::remove_all(dir);
}

TEST(RosbagImport, Ros2McapImportEqualsTheRos1BagsFileForFile) {
  const fs::path dir = testing::TempDir();
  const Episode sample = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  const std::string bag = (dir / "raw.bag").string(), mcap = (dir / "raw.mcap").string();
  WriteRawRgbdBag(sample, 0, kFrames, bag);
  WriteRawRgbdMcap(sample, 0, kFrames, mcap, "zstd");
  EXPECT_TRUE(IsRos2Recording(mcap));
  EXPECT_FALSE(IsRos2Recording(bag));
  const std::string ros1 = Import(bag, dir / "ros1", kPngCompressionDefault);
  RosbagImportInput input;
  input.bags = {mcap};
  input.output = (dir / "ros2").string();
  const RosbagImportSummary summary = RunRosbagImport(input, RosbagImportOptions(), nullptr);
  EXPECT_EQ(summary.storage, "rosbag2 mcap");
  EXPECT_EQ(summary.frames, kFrames);
  EXPECT_EQ(summary.layout, "realsense-ros");
  EXPECT_EQ(summary.cameras[0].depth_encoding, "32FC1");
  int files = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(ros1)) {
    if (!e.is_regular_file() || e.path().filename() == ".p4d_import") continue;
    const fs::path relative = fs::relative(e.path(), ros1);
    EXPECT_EQ(Bytes(e.path()), Bytes(dir / "ros2" / relative)) << relative;
    ++files;
  }
  EXPECT_EQ(files, 2 * kFrames + 2);  // rgb and depth per frame, rig.yaml, timestamps.txt
  // What p4d info lists of it: 2 camera_infos and 3 frames of colour and depth, 3 frames of 30 fps.
  const std::string listing = DescribeRecording({mcap});
  EXPECT_NE(listing.find("storage: rosbag2 mcap (compression mcap chunks: zstd)\n"), std::string::npos) << listing;
  EXPECT_NE(listing.find("messages: 8\n"), std::string::npos) << listing;
  EXPECT_NE(listing.find("  /cam0/color/image_raw | sensor_msgs/msg/Image | 3 messages\n"), std::string::npos)
      << listing;
  EXPECT_NE(listing.find("time: 1700000000.000000000 s to 1700000000.0666"), std::string::npos)  // 238 ns of a double
      << listing;
  EXPECT_INPUT_ERROR(RunRosbagImport({{mcap, bag}, {}, (dir / "mix").string()}, RosbagImportOptions(), nullptr),
                     "expected one ROS 2 recording (a rosbag2 folder holds its splits) or ROS 1 bags");
  fs::remove_all(dir);
}

TEST(WriteRawRgbdBag, RefusesFramesOrCamerasTheEpisodeLacks) {
  const fs::path dir = testing::TempDir();
  const Episode sample = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  EXPECT_INPUT_ERROR(WriteRawRgbdBag(sample, 0, sample.num_frames() + 1, (dir / "b.bag").string()), "frames");
  EXPECT_INPUT_ERROR(WriteRawRgbdBag(sample, 5, 1, (dir / "b.bag").string()), "camera");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p4d
