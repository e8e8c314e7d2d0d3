// p4d import rosbag's PNG level (issue 25): the option's Check, the level reaching the written files, the same
// pixels at every level and the same bytes on every run; on bags written by WriteRawRgbdBag from a bundled sample.
#include "geometry/rosbag/rosbag_import.h"

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/test_util.h"
#include "geometry/episode.h"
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
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", f);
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

TEST(WriteRawRgbdBag, RefusesFramesOrCamerasTheEpisodeLacks) {
  const fs::path dir = testing::TempDir();
  const Episode sample = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  EXPECT_INPUT_ERROR(WriteRawRgbdBag(sample, 0, sample.num_frames() + 1, (dir / "b.bag").string()), "frames");
  EXPECT_INPUT_ERROR(WriteRawRgbdBag(sample, 5, 1, (dir / "b.bag").string()), "camera");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p4d
