#include "geometry/episode.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"
#include "geometry/synthetic/synthetic_scene.h"
#include "geometry/test_episode.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;
using testing::MakeSyntheticEpisode;
using testing::TempDir;
using testing::WriteText;

TEST(OpenEpisode, ListsCamerasFramesMasksAndTimestamps) {
  const fs::path dir = MakeSyntheticEpisode();
  const Episode episode = OpenEpisode(dir.string());
  EXPECT_EQ(episode.layout, EpisodeLayout::kP4d);
  EXPECT_EQ(episode.num_cameras(), 2);
  EXPECT_EQ(episode.frames, (std::vector<int64_t>{0, 1, 2}));
  ASSERT_EQ(episode.timestamps_s.size(), 3u);
  EXPECT_DOUBLE_EQ(episode.timestamps_s[2], 2 / 30.0);
  EXPECT_TRUE(episode.has_masks(0));
  const RgbdFrame frame = LoadFrame(episode, 1, 2);
  EXPECT_EQ(frame.depth.width, 64);
  EXPECT_EQ(frame.color.rgb.size(), 64u * 48 * 3);
  EXPECT_EQ(frame.mask.data.size(), 64u * 48);
}

TEST(OpenEpisode, MissingRigFile) {
  const fs::path dir = MakeSyntheticEpisode();
  fs::remove(dir / "rig.yaml");
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "rig.yaml: rig file: expected an existing rig.yaml, found no such file");
}

TEST(OpenEpisode, EmptyEpisode) {
  const fs::path dir = MakeSyntheticEpisode();
  for (const char* camera : {"cam0", "cam1"}) {
    for (const char* kind : {"rgb", "depth", "mask"}) {
      fs::remove_all(dir / camera / kind);
      fs::create_directories(dir / camera / kind);
    }
  }
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "frames: expected at least one RGB-D frame, found an empty episode");
}

TEST(OpenEpisode, FrameMissingInOneCamera) {
  const fs::path dir = MakeSyntheticEpisode();
  fs::remove(dir / "cam1" / "rgb" / "000001.png");
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "cam1/rgb: frame 1: expected an image for every frame of");
}

TEST(OpenEpisode, DepthFrameMissing) {
  const fs::path dir = MakeSyntheticEpisode();
  fs::remove(dir / "cam0" / "depth" / "000002.png");
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "cam0/depth: frame 2: expected an image for every frame");
}

TEST(OpenEpisode, FileNameThatIsNotAFrameNumber) {
  const fs::path dir = MakeSyntheticEpisode();
  fs::copy_file(dir / "cam0" / "rgb" / "000000.png", dir / "cam0" / "rgb" / "first.png");
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "first.png: file name: expected a frame number");
}

TEST(LoadFrame, DepthOfAnotherSizeThanRgb) {
  const fs::path dir = MakeSyntheticEpisode();
  DepthImage small{32, 24, std::vector<uint16_t>(32 * 24, 1000)};
  SaveDepthPng(small, (dir / "cam0" / "depth" / "000001.png").string());
  const Episode episode = OpenEpisode(dir.string());
  EXPECT_INPUT_ERROR(LoadFrame(episode, 0, 1), "000001.png: depth image size: expected 64x48 (camera 'cam0' in the rig), found 32x24");
}

TEST(LoadFrame, EightBitDepthIsRejected) {
  const fs::path dir = MakeSyntheticEpisode();
  ColorImage grey{64, 48, std::vector<uint8_t>(64 * 48 * 3, 100)};
  SaveColorPng(grey, (dir / "cam0" / "depth" / "000000.png").string());
  const Episode episode = OpenEpisode(dir.string());
  EXPECT_INPUT_ERROR(LoadFrame(episode, 0, 0), "depth image: expected 16-bit single-channel PNG, found 8-bit 3-channel 64x48");
}

TEST(LoadFrame, TruncatedPngIsRejected) {
  const fs::path dir = MakeSyntheticEpisode();
  const fs::path path = dir / "cam1" / "depth" / "000000.png";
  const std::string bytes = ReadFileToString(path.string());
  WriteFileAtomically(path.string(), bytes.substr(0, bytes.size() / 2));
  const Episode episode = OpenEpisode(dir.string());
  EXPECT_INPUT_ERROR(LoadFrame(episode, 1, 0), "expected a decodable PNG or JPEG, found a truncated file");
}

TEST(OpenEpisode, MovingCameraWithoutPoseForAFrame) {
  const fs::path dir = MakeSyntheticEpisode();
  Rig rig = ReadRig((dir / "rig.yaml").string());
  rig.cameras[1].world_from_camera_per_frame = {{0, *rig.cameras[1].static_world_from_camera},
                                                {1, *rig.cameras[1].static_world_from_camera}};
  rig.cameras[1].static_world_from_camera.reset();
  WriteRig(rig, (dir / "rig.yaml").string());
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "cam1/poses.txt: frame 2: expected a world_from_camera pose");
}

// A three-frame TUM RGB-D folder: rgb at 30 Hz, depth offset by 5 ms, ground truth at 100 Hz; one RGB frame has
// no depth within 20 ms.
fs::path MakeTumFolder() {
  const fs::path dir = TempDir() / "rgbd_dataset_freiburg1_xyz";
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  std::string rgb = "# color images\n# timestamp filename\n", depth = "# depth maps\n# timestamp filename\n";
  std::string groundtruth = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  const double t0 = 1305031102.175304;
  for (int i = 0; i < 4; ++i) {
    const double t = t0 + i / 30.0;
    char name[64];
    std::snprintf(name, sizeof(name), "%.6f.png", t);
    SaveColorPng({640, 480, std::vector<uint8_t>(640 * 480 * 3, 80)}, (dir / "rgb" / name).string());
    rgb += "  " + std::to_string(t) + " rgb/" + name + "\n";
    if (i != 2) {
      std::snprintf(name, sizeof(name), "%.6f.png", t + 0.005);
      SaveDepthPng({640, 480, std::vector<uint16_t>(640 * 480, 5000)}, (dir / "depth" / name).string());
      depth += std::to_string(t + 0.005) + " depth/" + name + "\n";
    }
  }
  for (int i = -5; i < 20; ++i) {
    const double t = t0 + i / 100.0;
    groundtruth += std::to_string(t) + " " + std::to_string(0.01 * i) + " 1.5 0.8 0 0 0 1\n";
  }
  WriteText(dir / "rgb.txt", rgb);
  WriteText(dir / "depth.txt", depth);
  WriteText(dir / "groundtruth.txt", groundtruth);
  return dir;
}

TEST(OpenEpisode, ReadsTumLayoutWithNearestTimestampAssociation) {
  const fs::path dir = MakeTumFolder();
  const Episode episode = OpenEpisode(dir.string());
  EXPECT_EQ(episode.layout, EpisodeLayout::kTum);
  ASSERT_EQ(episode.num_cameras(), 1);
  EXPECT_EQ(episode.num_frames(), 3);  // frame 2 has no depth within 20 ms
  EXPECT_EQ(episode.unassociated_frames, 1);
  const RigCamera& camera = episode.rig.cameras[0];
  EXPECT_DOUBLE_EQ(camera.depth_scale_m, 1.0 / 5000);
  // The folder's name identifies freiburg1: its published calibration, with distortion.
  EXPECT_EQ(camera.intrinsics.fx, 517.306408);
  EXPECT_EQ(camera.intrinsics.distortion_model, DistortionModel::kOpenCv);
  EXPECT_EQ(episode.intrinsics_source, "TUM freiburg1 (published calibration)");
  EXPECT_TRUE(camera.is_moving());
  // Poses interpolated at the image time: RGB frame 3 is at t0 + 0.1 s (tx = 0.10), frame 1 at t0 + 0.0333 s.
  EXPECT_NEAR(camera.WorldFromCamera(2).translation().x(), 0.10, 1e-6);
  EXPECT_NEAR(camera.WorldFromCamera(1).translation().x(), 0.01 / 0.3, 1e-6);
  EXPECT_NE(episode.files[0][2].depth.find("depth/"), std::string::npos);
  const RgbdFrame frame = LoadFrame(episode, 0, 0);
  EXPECT_EQ(frame.depth.at(10, 10), 5000);
}

TEST(OpenEpisode, TumIntrinsicsComeFromTheHeaderTheFolderOrTheRosDefaults) {
  const fs::path dir = MakeTumFolder();
  const fs::path renamed = dir.parent_path() / "my_recording";
  fs::remove_all(renamed);
  fs::rename(dir, renamed);
  Episode episode = OpenEpisode(renamed.string());
  EXPECT_EQ(episode.rig.cameras[0].intrinsics.fx, 525.0);
  EXPECT_EQ(episode.intrinsics_source, "ROS defaults (sequence not identified)");
  const std::string lists = ReadFileToString((renamed / "rgb.txt").string());
  WriteText(renamed / "rgb.txt", "# file: 'rgbd_dataset_freiburg3_teddy.bag'\n" + lists);
  episode = OpenEpisode(renamed.string());
  EXPECT_EQ(episode.rig.cameras[0].intrinsics.fx, 535.4);
  EXPECT_EQ(episode.rig.cameras[0].intrinsics.cy, 247.6);
  EXPECT_EQ(episode.rig.cameras[0].intrinsics.distortion_model, DistortionModel::kNone);
}

TEST(OpenEpisode, TumEntriesWithMissingFilesAreSkippedAndCounted) {
  const fs::path dir = MakeTumFolder();
  const Episode full = OpenEpisode(dir.string());
  fs::remove(full.files[0][1].rgb);
  const Episode excerpt = OpenEpisode(dir.string());
  EXPECT_EQ(excerpt.num_frames(), 2);
  EXPECT_EQ(excerpt.missing_files, 1);
  EpisodeOptions options;
  options.tum_min_frames = 3;
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string(), options),
                     "rgb.txt: frames: expected at least 3 RGB frame(s) with their files, depth and a pose");
}

TEST(OpenEpisode, TumPosesFallBackToTheNearestAcrossALargeGap) {
  const fs::path dir = MakeTumFolder();
  EpisodeOptions options;
  options.tum_max_pose_gap_s = 0;  // nearest pose only
  const Episode episode = OpenEpisode(dir.string(), options);
  EXPECT_NEAR(episode.rig.cameras[0].WorldFromCamera(1).translation().x(), 0.03, 1e-6);  // pose at t0 + 0.03 s
}

TEST(OpenEpisode, TimeDifferenceOutOfRangeIsInputError) {
  const fs::path dir = MakeTumFolder();
  EpisodeOptions options;
  options.tum_max_time_difference_s = 0;
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string(), options),
                     "EpisodeOptions.tum_max_time_difference_s = 0 (must be in (0, 1])");
}

TEST(OpenEpisode, TumWithoutGroundTruthIsInputError) {
  const fs::path dir = MakeTumFolder();
  fs::remove(dir / "groundtruth.txt");
  EXPECT_INPUT_ERROR(OpenEpisode(dir.string()), "groundtruth.txt: file: expected TUM ground-truth poses");
}

// A format of the registry tests: claims names ending in ".fake", says which format opened it in the path.
bool IsFake(const std::string& path) { return fs::path(path).extension() == ".fake"; }
Episode OpenFake(const std::string& path, const EpisodeOptions& /*options*/) {
  Episode episode;
  episode.path = "fake: " + path;
  return episode;
}
Episode OpenOtherFake(const std::string& path, const EpisodeOptions& /*options*/) {
  Episode episode;
  episode.path = "other: " + path;
  return episode;
}
bool ClaimsAll(const std::string& /*path*/) { return true; }

TEST(EpisodeFormats, APathNoFormatClaimsIsTheFolderError) {
  const EpisodeFormats formats;
  const std::string missing = (TempDir() / "none").string();
  EXPECT_INPUT_ERROR(formats.Open(missing, {}),
                     missing + ": episode: expected an episode folder, found no such folder");
  EXPECT_INPUT_ERROR(OpenEpisode(missing), missing + ": episode: expected an episode folder, found no such folder");
  const fs::path file = TempDir() / "file.txt";
  WriteText(file, "not an episode\n");
  EXPECT_INPUT_ERROR(OpenEpisode(file.string()),
                     file.string() + ": episode: expected an episode folder, found no such folder");
}

TEST(EpisodeFormats, AddedFormatsAreAskedInOrderBeforeTheBuiltInFolders) {
  EpisodeFormats formats;
  EXPECT_EQ(formats.Names(), (std::vector<std::string>{"tum", "p4d"}));
  formats.Add({"fake", &IsFake, &OpenFake});
  formats.Add({"all", &ClaimsAll, &OpenOtherFake});
  EXPECT_EQ(formats.Names(), (std::vector<std::string>{"fake", "all", "tum", "p4d"}));
  EXPECT_EQ(formats.Open("x.fake", {}).path, "fake: x.fake");
  EXPECT_EQ(formats.Open("x.other", {}).path, "other: x.other");
  // A P4D folder too: the added formats come first.
  EXPECT_EQ(formats.Open(MakeSyntheticEpisode().string(), {}).path.rfind("other: ", 0), 0u);
}

TEST(EpisodeFormats, AFormatAddedAgainIsReplacedWhereItStands) {
  EpisodeFormats formats;
  formats.Add({"fake", &IsFake, &OpenFake});
  formats.Add({"all", &ClaimsAll, &OpenOtherFake});
  formats.Add({"fake", &IsFake, &OpenOtherFake});
  EXPECT_EQ(formats.Names(), (std::vector<std::string>{"fake", "all", "tum", "p4d"}));
  EXPECT_EQ(formats.Open("x.fake", {}).path, "other: x.fake");
}

TEST(EpisodeFormats, BuiltInFoldersOpenTheirLayouts) {
  const EpisodeFormats formats;
  EXPECT_EQ(formats.Open(MakeSyntheticEpisode().string(), {}).layout, EpisodeLayout::kP4d);
  EXPECT_EQ(formats.Open(MakeTumFolder().string(), {}).layout, EpisodeLayout::kTum);
}

TEST(EpisodeFormats, LayoutNamesAreTheFormatsWords) {
  EXPECT_STREQ(LayoutName(EpisodeLayout::kP4d), "p4d");
  EXPECT_STREQ(LayoutName(EpisodeLayout::kTum), "tum");
  EXPECT_STREQ(LayoutName(EpisodeLayout::kRobomimic), "robomimic");
  EXPECT_STREQ(LayoutName(EpisodeLayout::kRosbag), "rosbag");
  EXPECT_STREQ(LayoutName(EpisodeLayout::kRosbag2), "rosbag2");
}

}  // namespace
}  // namespace p4d
