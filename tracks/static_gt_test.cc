#include "tracks/static_gt.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace {

// The analytic sample's table is static and its cameras fixed: for the ground truth's background points, the static
// ground truth must agree with the exact (ray-cast) visibility of the simulation.
TEST(RunStaticGroundTruth, AgreesWithTheExactVisibilityOfTheSyntheticTable) {
  const Episode episode = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  const Tracks gt = ReadTracks((testing::Sample("synthetic_tabletop") / "gt_tracks.h5").string());
  std::vector<int> table;
  for (int i = 0; i < gt.num_points; ++i) {
    if (gt.label[i] == static_cast<uint8_t>(PointLabel::kBackground)) table.push_back(i);
  }
  ASSERT_GT(table.size(), 50u);
  const Tracks queries = SelectPoints(gt, table);
  const StaticGroundTruthResult result = RunStaticGroundTruth({episode, &queries}, {}, nullptr);
  ASSERT_EQ(result.tracks.num_points, queries.num_points);
  ASSERT_EQ(result.tracks.camera_names, gt.camera_names);
  int64_t agree = 0;
  for (size_t k = 0; k < result.tracks.visible_per_camera.size(); ++k) {
    agree += result.tracks.visible_per_camera[k] == queries.visible_per_camera[k];
  }
  const double agreement = static_cast<double>(agree) / result.tracks.visible_per_camera.size();
  std::printf("static ground truth vs exact visibility on the synthetic table: %.4f agree\n", agreement);
  EXPECT_GT(agreement, 0.99);  // measured 0.9964
  EXPECT_EQ(result.tracks.point(5, 3), queries.point(0, 3));  // static points do not move
  // Every (camera, frame, point) not visible is counted under one reason; the table's points are hidden by the box
  // and the sphere (nearer depth), none falls on a sensor hole of the clean render.
  const StaticGroundTruthSummary::Hidden& h = result.summary.hidden;
  const int64_t visible = std::count(result.tracks.visible_per_camera.begin(), result.tracks.visible_per_camera.end(), 1);
  EXPECT_EQ(h.outside_image + h.no_depth + h.nearer + h.farther + visible,
            static_cast<int64_t>(result.tracks.visible_per_camera.size()));
  EXPECT_GT(h.nearer, 0);
  EXPECT_EQ(h.no_depth, 0);
}

TEST(RunStaticGroundTruth, SampledQueriesAreSeededAndBadOptionsAreInputErrors) {
  const Episode episode = OpenEpisode(testing::Sample("synthetic_tabletop").string());
  StaticGroundTruthOptions options;
  options.num_points = 40;
  const StaticGroundTruthResult a = RunStaticGroundTruth({episode}, options, nullptr);
  EXPECT_EQ(a.summary.points, 40);
  EXPECT_EQ(a.tracks.points, RunStaticGroundTruth({episode}, options, nullptr).tracks.points);
  options.seed = 2;
  EXPECT_NE(a.tracks.points, RunStaticGroundTruth({episode}, options, nullptr).tracks.points);
  // At the query frame every sampled point is visible in the camera it was sampled in.
  EXPECT_GT(a.summary.visible_fraction, 0.3);
  options = {};
  options.query_frame = 99;
  EXPECT_INPUT_ERROR((RunStaticGroundTruth({episode}, options, nullptr)),
                     "StaticGroundTruthOptions.query_frame = 99 (the episode has 12 frames)");
  options = {};
  options.depth_tolerance_m = -1;
  EXPECT_INPUT_ERROR((RunStaticGroundTruth({episode}, options, nullptr)),
                     "StaticGroundTruthOptions.depth_tolerance_m = -1 (must be >= 0)");
}

// The moving-scene view: each point at frame t is camera_from_world(t) x its world point, visibility and shape kept,
// every label the one asked for.
TEST(StaticTracksInCamera, MapsEveryFrameIntoTheCameraAndRelabels) {
  Episode episode;
  RigCamera camera;
  camera.name = "cam";
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translate(Eigen::Vector3d(0.1, -0.2, 0.3));
  moved.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()));
  camera.world_from_camera_per_frame[0] = Eigen::Isometry3d::Identity();
  camera.world_from_camera_per_frame[1] = moved;
  episode.rig.cameras.push_back(camera);
  episode.frames = {0, 1};
  Tracks tracks = Tracks::Zeros(2, 1);
  tracks.point(0, 0) = tracks.point(1, 0) = Eigen::Vector3f(0.5f, 0.25f, 2.0f);
  tracks.visible = {1, 0};
  tracks.label[0] = static_cast<uint8_t>(PointLabel::kBackground);
  const Tracks in_camera = StaticTracksInCamera(tracks, episode, 0, PointLabel::kObject);
  EXPECT_TRUE(in_camera.point(0, 0).isApprox(tracks.point(0, 0)));
  const Eigen::Vector3f expected = (moved.inverse() * Eigen::Vector3d(0.5, 0.25, 2.0)).cast<float>();
  EXPECT_LT((in_camera.point(1, 0) - expected).norm(), 1e-6f);
  EXPECT_EQ(in_camera.visible, tracks.visible);
  EXPECT_EQ(in_camera.label[0], static_cast<uint8_t>(PointLabel::kObject));
}

}  // namespace
}  // namespace p4d
