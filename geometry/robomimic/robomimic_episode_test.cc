#include "geometry/robomimic/robomimic_episode.h"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 8, kHeight = 6, kFrames = 2;
constexpr double kNear = 0.05, kFar = 50;

// A robomimic demo of two 8x6 frames: camera "agentview" (depth z = 1 + 0.1 row + 0.01 column metres, colour red =
// row) and an eye-in-hand camera; depth metric top-down or a z-buffer bottom-up.
fs::path MakeDemo(bool zbuffer, bool camera_info = true) {
  const fs::path path = testing::TempDir() / "demo.hdf5";
  H5::H5File file(path.string(), H5F_ACC_TRUNC);
  H5::Group demo = file.createGroup("data").createGroup("demo_3");
  H5::Group obs = demo.createGroup("obs");
  for (const std::string camera : {"agentview", "robot0_eye_in_hand"}) {
    std::vector<uint8_t> rgb;
    std::vector<float> depth;
    for (int f = 0; f < kFrames; ++f) {
      for (int v = 0; v < kHeight; ++v) {
        const int row = zbuffer ? kHeight - 1 - v : v;  // stored row v holds image row `row`
        for (int u = 0; u < kWidth; ++u) {
          rgb.insert(rgb.end(), {static_cast<uint8_t>(row), static_cast<uint8_t>(f), 0});
          const double z = 1 + 0.1 * row + 0.01 * u;
          depth.push_back(static_cast<float>(zbuffer ? (1 - kNear / z) / (1 - kNear / kFar) : z));
        }
      }
    }
    const hsize_t image_dims[4] = {kFrames, kHeight, kWidth, 3}, depth_dims[3] = {kFrames, kHeight, kWidth};
    obs.createDataSet(camera + "_image", H5::PredType::NATIVE_UINT8, H5::DataSpace(4, image_dims))
        .write(rgb.data(), H5::PredType::NATIVE_UINT8);
    obs.createDataSet(camera + "_depth", H5::PredType::NATIVE_FLOAT, H5::DataSpace(3, depth_dims))
        .write(depth.data(), H5::PredType::NATIVE_FLOAT);
  }
  if (camera_info) {
    const std::string info =
        R"({"agentview": {"intrinsics": [[10, 0, 4], [0, 11, 3], [0, 0, 1]],
                          "extrinsics": [[1, 0, 0, 0.5], [0, -1, 0, 0], [0, 0, -1, 2], [0, 0, 0, 1]]},
            "robot0_eye_in_hand": {"intrinsics": [[10, 0, 4], [0, 10, 3], [0, 0, 1]],
                                   "extrinsics": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}})";
    const H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    demo.createAttribute("camera_info", type, H5::DataSpace(H5S_SCALAR)).write(type, info);
  }
  return path;
}

TEST(RobomimicEpisode, MetricDepthTopDownFromCameraInfo) {
  RegisterEpisodeFormat(RobomimicEpisodeFormat());
  const fs::path path = MakeDemo(false);
  const Episode episode = OpenEpisode(path.string() + "#demo_3");
  EXPECT_EQ(episode.layout, EpisodeLayout::kRobomimic);
  ASSERT_EQ(episode.num_cameras(), 1);  // the eye-in-hand camera is left out, and said
  ASSERT_EQ(episode.skipped_cameras.size(), 1u);
  EXPECT_NE(episode.skipped_cameras[0].find("robot0_eye_in_hand"), std::string::npos);
  EXPECT_NE(episode.depth_source.find("metric, top-down"), std::string::npos);
  EXPECT_EQ(episode.frames, (std::vector<int64_t>{0, 1}));
  const RigCamera& camera = episode.rig.cameras[0];
  EXPECT_EQ(camera.name, "agentview");
  EXPECT_DOUBLE_EQ(camera.intrinsics.fx, 10);
  EXPECT_DOUBLE_EQ(camera.intrinsics.fy, 11);
  EXPECT_DOUBLE_EQ(camera.intrinsics.cx, 3.5);  // robosuite's W / 2 in P4D's pixel-centre convention
  EXPECT_DOUBLE_EQ(camera.intrinsics.cy, 2.5);
  EXPECT_NEAR(camera.WorldFromCamera(0).translation().z(), 2, 1e-12);
  const RgbdFrame frame = LoadFrame(episode, 0, 1);
  EXPECT_EQ(frame.color.rgb[(4 * kWidth + 2) * 3], 4);  // red = image row
  EXPECT_EQ(frame.color.rgb[1], 1);                     // green = frame
  EXPECT_NEAR(frame.depth.at(2, 4) * camera.depth_scale_m, 1 + 0.4 + 0.02, 1e-4);
  EXPECT_NE(FrameDepthName(episode, 0, 1).find("obs/agentview_depth[1]"), std::string::npos);
}

TEST(RobomimicEpisode, ZBufferBottomUpDetectedAndConvertedWithTheClipPlanes) {
  RegisterEpisodeFormat(RobomimicEpisodeFormat());
  const fs::path path = MakeDemo(true);
  EXPECT_INPUT_ERROR(OpenEpisode(path.string() + "#demo_3"),  // no near/far given
                     "#demo_3: depth: expected metric depth, or --robomimic-znear-m and --robomimic-zfar-m");
  EpisodeOptions options;
  options.robomimic_znear_m = kNear;
  options.robomimic_zfar_m = kFar;
  const Episode episode = OpenEpisode(path.string() + "#demo_3", options);
  EXPECT_NE(episode.depth_source.find("z-buffer, bottom-up"), std::string::npos);
  const RgbdFrame frame = LoadFrame(episode, 0, 0);
  EXPECT_EQ(frame.color.rgb[(4 * kWidth + 2) * 3], 4);  // flipped back to top-down
  EXPECT_NEAR(frame.depth.at(2, 4) * episode.rig.cameras[0].depth_scale_m, 1.42, 1e-4);
  options.robomimic_depth = Hdf5Depth::kMetric;  // forced: read as metres, unflipped
  const RgbdFrame forced = LoadFrame(OpenEpisode(path.string() + "#demo_3", options), 0, 0);
  EXPECT_EQ(forced.color.rgb[(4 * kWidth + 2) * 3], 1);
}

TEST(RobomimicEpisode, BadFilesNameWhatIsMissing) {
  RegisterEpisodeFormat(RobomimicEpisodeFormat());
  auto error_of = [](const std::string& episode) {
    try {
      OpenEpisode(episode);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const fs::path path = MakeDemo(false, false);
  EXPECT_NE(error_of(path.string() + "#demo_3").find("camera_info: expected robomimic's camera intrinsics"),
            std::string::npos);
  EXPECT_NE(error_of(path.string() + "#demo_9").find("data/demo_9: expected a robomimic demo group"), std::string::npos);
  EXPECT_NE(error_of(path.string()).find("expected FILE.hdf5#demo_N"), std::string::npos);
}

}  // namespace
}  // namespace p4d
