#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/test_camera.h"
#include "tracks/metrics.h"

namespace p4d {
namespace {

// One camera at the world origin looking along +z, f = 256 px on a 256 x 256 image: at z = 2.56 m the δ = 1 px
// threshold is exactly 1 cm, so the camera and world thresholds coincide.
Rig OneCamera() {
  RigCamera camera;
  camera.name = "cam";
  camera.intrinsics = testing::CentredPinhole(256, 256, 256);
  camera.static_world_from_camera = Eigen::Isometry3d::Identity();
  Rig rig;
  rig.cameras.push_back(camera);
  return rig;
}

Tracks TwoPointsTwoFrames() {
  Tracks tracks = Tracks::Zeros(2, 2);
  for (int t = 0; t < 2; ++t) {
    tracks.point(t, 0) = Eigen::Vector3f(0.1f, 0, 2.56f);
    tracks.point(t, 1) = Eigen::Vector3f(-0.1f, 0.05f, 2.56f);
  }
  tracks.visible = {1, 1, 1, 1};
  tracks.camera_names = {"cam"};
  tracks.visible_per_camera = {1, 1, 1, 1};
  return tracks;
}

TEST(RunEval, MatchesHandComputedTapVid3dNumbers) {
  const Tracks gt = TwoPointsTwoFrames();
  Tracks pred = gt;
  pred.camera_names.clear();
  pred.visible_per_camera.clear();
  pred.point(0, 1) += Eigen::Vector3f(0.03f, 0, 0);  // 3 cm off: within δ = 4, 8, 16 only
  pred.visible = {1, 1, 1, 0};                       // point 1 predicted occluded at frame 1 (exact position)
  const EvalResult result = RunEval(gt, pred, OneCamera(), {});
  ASSERT_EQ(result.per_camera.size(), 1u);
  const TrackMetrics& m = result.per_camera[0];
  EXPECT_DOUBLE_EQ(m.occlusion_accuracy, 0.75);
  const std::array<double, 5> pts = {0.75, 0.75, 1, 1, 1}, jaccard = {0.4, 0.4, 0.75, 0.75, 0.75};
  for (int k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(m.pts_within[k], pts[k]) << k;
    EXPECT_DOUBLE_EQ(m.jaccard[k], jaccard[k]) << k;
  }
  EXPECT_DOUBLE_EQ(m.average_pts_within, 0.9);
  EXPECT_NEAR(m.average_jaccard, 0.61, 1e-12);
  // The world thresholds (1-16 cm) equal the camera's here.
  EXPECT_NEAR(result.world.average_jaccard, 0.61, 1e-12);
  EXPECT_DOUBLE_EQ(result.world.average_pts_within, 0.9);
}

TEST(RunEval, MedianScalingUndoesAGlobalScale) {
  const Tracks gt = TwoPointsTwoFrames();
  Tracks pred = gt;
  for (float& v : pred.points) v *= 0.5f;
  EvalOptions options;
  EXPECT_LT(RunEval(gt, pred, OneCamera(), options).per_camera[0].average_jaccard, 0.01);
  options.scaling = Scaling::kMedian;
  const TrackMetrics m = RunEval(gt, pred, OneCamera(), options).per_camera[0];
  EXPECT_NEAR(m.scale, 2.0, 1e-6);
  EXPECT_DOUBLE_EQ(m.average_jaccard, 1.0);
  EXPECT_DOUBLE_EQ(m.occlusion_accuracy, 1.0);
}

TEST(RunEval, MismatchedTracksAreInputErrors) {
  const Tracks gt = TwoPointsTwoFrames();
  const Tracks other = Tracks::Zeros(2, 3);
  EXPECT_INPUT_ERROR(RunEval(gt, other, OneCamera(), {}), "the ground truth's 2 frames x 2 points");
  EvalOptions options;
  options.cameras = {"side"};
  EXPECT_INPUT_ERROR(RunEval(gt, gt, OneCamera(), options), "visibility for camera 'side'");
  options.short_side_px = 0;  // an unknown --scaling name is refused by the flag (tests/cli_test.sh)
  EXPECT_INPUT_ERROR(RunEval(gt, gt, OneCamera(), options), "EvalOptions.short_side_px = 0 (must be > 0)");
}

TEST(CameraMean, AveragesTheScoresAddsTheCountsAndKeepsTheScale) {
  TrackMetrics a, b;
  a.occlusion_accuracy = 0.5;
  b.occlusion_accuracy = 1;
  a.jaccard = {0.1, 0.2, 0.3, 0.4, 0.5};
  b.jaccard = {0.3, 0.4, 0.5, 0.6, 0.7};
  a.average_jaccard = 0.2;
  b.average_jaccard = 0.4;
  a.scale = 2;
  b.scale = 3;
  a.pairs = 10;
  b.pairs = 30;
  a.gt_visible = 4;
  b.gt_visible = 5;
  const TrackMetrics mean = CameraMean({a, b});
  EXPECT_DOUBLE_EQ(mean.occlusion_accuracy, 0.75);
  EXPECT_DOUBLE_EQ(mean.jaccard[0], 0.2);
  EXPECT_DOUBLE_EQ(mean.jaccard[4], 0.6);
  EXPECT_DOUBLE_EQ(mean.average_jaccard, 0.30000000000000004);  // 0.5 x 0.2 + 0.5 x 0.4
  EXPECT_EQ(mean.scale, 1);
  EXPECT_EQ(mean.pairs, 40);
  EXPECT_EQ(mean.gt_visible, 9);
  EXPECT_EQ(CameraMean({}).pairs, 0);
  int fields = 0;
  TrackMetrics::VisitFields([&](const char*, auto, TrackMetrics::Combine) { ++fields; });
  EXPECT_EQ(fields, 9);  // every member of TrackMetrics
}

}  // namespace
}  // namespace p4d
