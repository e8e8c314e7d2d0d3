#include "geometry/lift/lift.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/synthetic/synthetic_scene.h"

namespace p4d {
namespace {

CameraIntrinsics Intrinsics(bool distorted) {
  CameraIntrinsics k{64, 48, 60.0, 61.0, 31.7, 23.2, DistortionModel::kNone, {0, 0, 0, 0, 0}};
  if (distorted) {
    k.distortion_model = DistortionModel::kOpenCv;
    k.distortion = {-0.2, 0.05, 0.001, -0.002, 0.01};
  }
  return k;
}

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.2, -1, 0.4).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.3, -0.2, 0.9);
  return pose;
}

DepthImage Constant(uint16_t value) { return {64, 48, std::vector<uint16_t>(64 * 48, value)}; }

TEST(LiftDepthImage, FrontoParallelPlaneLiftsToExactWorldPoints) {
  const CameraIntrinsics k = Intrinsics(false);
  const Eigen::Isometry3d world_from_camera = SomePose();
  PointCloud cloud;
  LiftCounts counts;
  LiftDepthImage(Constant(1250), RayTable::Compute(k), 0.001, world_from_camera, LiftOptions(), nullptr, nullptr,
                 &cloud, &counts);
  ASSERT_EQ(cloud.size(), 64u * 48);
  EXPECT_EQ(counts.lifted, 64 * 48);
  double worst = 0;
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      const Eigen::Vector3d expected =
          world_from_camera * Eigen::Vector3d((u - k.cx) / k.fx * 1.25, (v - k.cy) / k.fy * 1.25, 1.25);
      worst = std::max(worst, (cloud.points_in_world[v * 64 + u].cast<double>() - expected).norm());
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(LiftDepthImage, DistortedPlanePointsReprojectToTheirPixels) {
  const CameraIntrinsics k = Intrinsics(true);
  const Eigen::Isometry3d world_from_camera = SomePose();
  PointCloud cloud;
  LiftDepthImage(Constant(800), RayTable::Compute(k), 0.001, world_from_camera, LiftOptions(), nullptr, nullptr, &cloud,
                 nullptr);
  ASSERT_EQ(cloud.size(), 64u * 48);
  double worst_depth = 0, worst_pixel = 0;
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) {
      const Eigen::Vector3d in_camera = world_from_camera.inverse() * cloud.points_in_world[v * 64 + u].cast<double>();
      worst_depth = std::max(worst_depth, std::abs(in_camera.z() - 0.8));
      worst_pixel = std::max(worst_pixel, (k.Project(in_camera) - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst_depth, 1e-6);
  EXPECT_LT(worst_pixel, 1e-4);  // float32 points
}

TEST(LiftDepthImage, SkipsPixelsOutsideDepthRange) {
  DepthImage depth = Constant(1000);
  for (int u = 0; u < 64; ++u) {
    depth.data[u] = 50;               // row 0: 5 cm, nearer than min_depth_m
    depth.data[47 * 64 + u] = 0;      // row 47: no depth
    depth.data[20 * 64 + u] = 60000;  // row 20: 60 m, farther than max_depth_m
  }
  LiftOptions options;
  options.min_depth_m = 0.1;
  options.max_depth_m = 10;
  options.flying_pixel_max_jump = 0;  // the rows above would otherwise be edges
  PointCloud cloud;
  LiftCounts counts;
  LiftDepthImage(depth, RayTable::Compute(Intrinsics(false)), 0.001, Eigen::Isometry3d::Identity(), options, nullptr,
                 nullptr, &cloud, &counts);
  EXPECT_EQ(counts.out_of_range, 128);
  EXPECT_EQ(counts.no_depth, 64);
  EXPECT_EQ(counts.lifted, 64 * 45);
  EXPECT_EQ(static_cast<int64_t>(cloud.size()), counts.lifted);
}

TEST(LiftDepthImage, FlyingPixelFilterDropsBothSidesOfADepthStep) {
  DepthImage depth = Constant(1000);
  for (int v = 0; v < 48; ++v) {
    for (int u = 32; u < 64; ++u) depth.data[v * 64 + u] = 2000;
  }
  PointCloud cloud;
  LiftCounts counts;
  LiftDepthImage(depth, RayTable::Compute(Intrinsics(false)), 0.001, Eigen::Isometry3d::Identity(), LiftOptions(),
                 nullptr, nullptr, &cloud, &counts);
  EXPECT_EQ(counts.flying, 2 * 48);  // columns 31 and 32
  for (const Eigen::Vector3f& p : cloud.points_in_world) {
    EXPECT_TRUE(std::abs(p.z() - 1.0f) < 1e-6 || std::abs(p.z() - 2.0f) < 1e-6) << p.transpose();
  }
  // A 1 % slope between neighbours is a surface, not an edge.
  for (int u = 0; u < 64; ++u) {
    for (int v = 0; v < 48; ++v) depth.data[v * 64 + u] = static_cast<uint16_t>(1000 + 10 * u);
  }
  LiftCounts slope;
  LiftDepthImage(depth, RayTable::Compute(Intrinsics(false)), 0.001, Eigen::Isometry3d::Identity(), LiftOptions(),
                 nullptr, nullptr, &cloud, &slope);
  EXPECT_EQ(slope.flying, 0);
}

TEST(LiftDepthImage, CropBoxAndColoursAndLabels) {
  ColorImage color{64, 48, std::vector<uint8_t>(64 * 48 * 3)};
  LabelImage mask{64, 48, std::vector<uint16_t>(64 * 48)};
  for (int i = 0; i < 64 * 48; ++i) {
    color.rgb[3 * i] = static_cast<uint8_t>(i % 64);
    color.rgb[3 * i + 1] = static_cast<uint8_t>(i / 64);
    color.rgb[3 * i + 2] = 7;
    mask.data[i] = static_cast<uint16_t>(i % 64 < 10 ? 3 : 0);
  }
  LiftOptions options;
  options.crop_min_m = {0.0, -1, -1};  // keep x >= 0: the right half of the image (u >= cx)
  PointCloud cloud;
  LiftCounts counts;
  LiftDepthImage(Constant(1000), RayTable::Compute(Intrinsics(false)), 0.001, Eigen::Isometry3d::Identity(), options,
                 &color, &mask, &cloud, &counts);
  EXPECT_EQ(counts.cropped, 32 * 48);  // u = 0..31 lie at x < 0 (cx = 31.7)
  ASSERT_EQ(cloud.labels.size(), cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_GE(cloud.points_in_world[i].x(), 0.0f);
    const int u = cloud.colors[i][0];
    EXPECT_GE(u, 32);
    EXPECT_EQ(cloud.labels[i], 0);  // the labelled columns were cropped
    EXPECT_EQ(cloud.colors[i][2], 7);
  }
}

TEST(VoxelDownsample, AveragesPointsAndVotesLabels) {
  PointCloud cloud;
  // Three points in voxel [0, 0.1)^3 (labels 2, 2, 5) and one in [0.1, 0.2) x [0, 0.1)^2 (label 9).
  for (const auto& [x, label] : std::vector<std::pair<float, uint16_t>>{{0.01f, 2}, {0.03f, 2}, {0.05f, 5}, {0.15f, 9}}) {
    cloud.points_in_world.emplace_back(x, 0.05f, 0.05f);
    cloud.colors.push_back({static_cast<uint8_t>(label * 10), 0, 0});
    cloud.labels.push_back(label);
  }
  const PointCloud down = VoxelDownsample(cloud, 0.1);
  ASSERT_EQ(down.size(), 2u);
  ASSERT_EQ(down.labels.size(), 2u);
  for (size_t i = 0; i < down.size(); ++i) {
    if (down.points_in_world[i].x() < 0.1f) {
      EXPECT_NEAR(down.points_in_world[i].x(), 0.03f, 1e-6);
      EXPECT_EQ(down.labels[i], 2);
    } else {
      EXPECT_NEAR(down.points_in_world[i].x(), 0.15f, 1e-6);
      EXPECT_EQ(down.labels[i], 9);
    }
  }
}

TEST(VoxelDownsample, TooSmallVoxelForExtentIsInputError) {
  PointCloud cloud;
  cloud.points_in_world = {{0, 0, 0}, {1000, 1000, 1000}};
  cloud.colors = {{0, 0, 0}, {0, 0, 0}};
  EXPECT_INPUT_ERROR(VoxelDownsample(cloud, 1e-4), "LiftOptions.voxel_size_m");
}

TEST(RunLift, SyntheticSceneLiftsOntoItsSurfaces) {
  SyntheticSceneOptions scene_options;
  scene_options.width = 160;
  scene_options.height = 120;
  scene_options.num_frames = 4;
  scene_options.num_track_points = 0;
  const SyntheticScene scene(scene_options);
  const auto dir = testing::TempDir() / "episode";
  WriteSyntheticEpisode(scene, dir.string(), nullptr);
  const Episode episode = OpenEpisode(dir.string());
  LiftInput input{&episode, {3}};
  const LiftResult result = RunLift(input, LiftOptions(), nullptr);
  ASSERT_EQ(result.summary.per_camera.size(), 2u);
  int64_t pixels = 0;
  for (const LiftCounts& c : result.summary.per_camera) pixels += c.pixels;
  EXPECT_GT(result.summary.points, pixels / 2);
  ASSERT_TRUE(result.cloud.has_labels());
  double worst = 0;
  for (const Eigen::Vector3f& p : result.cloud.points_in_world) {
    worst = std::max(worst, scene.DistanceToSurface(p.cast<double>(), 3));
  }
  // Depth is quantised to 0.1 mm; both cameras (one with lens distortion) land on the true surfaces.
  EXPECT_LT(worst, 2e-4);
}

TEST(RunLift, UnknownCameraAndBadOptionsAreInputErrors) {
  SyntheticSceneOptions scene_options;
  scene_options.width = 32;
  scene_options.height = 24;
  scene_options.num_frames = 1;
  scene_options.num_track_points = 0;
  const auto dir = testing::TempDir() / "episode";
  WriteSyntheticEpisode(SyntheticScene(scene_options), dir.string(), nullptr);
  const Episode episode = OpenEpisode(dir.string());
  LiftOptions options;
  options.cameras = {"side"};
  EXPECT_INPUT_ERROR(RunLift({&episode, {0}}, options, nullptr), "camera: expected a camera of the rig, found 'side'");
  options = LiftOptions();
  options.max_depth_m = 0.05;
  EXPECT_INPUT_ERROR(RunLift({&episode, {0}}, options, nullptr), "LiftOptions.max_depth_m = 0.05 (must be > min_depth_m)");
  EXPECT_INPUT_ERROR(RunLift({&episode, {5}}, LiftOptions(), nullptr), "frame: expected a frame index in [0, 1), found 5");
}

}  // namespace
}  // namespace p4d
