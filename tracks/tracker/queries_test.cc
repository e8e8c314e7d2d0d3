#include "tracks/tracker/queries.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "tracks/tracker/test_views.h"

namespace p4d::tracker {
namespace {

// One camera at the origin facing a wall at 1 m whose right half (x > 0) carries mask value 3.
struct WallEpisode {
  WallEpisode() {
    RigCamera camera;
    camera.name = "cam";
    camera.intrinsics = testing::TestIntrinsics();
    camera.depth_scale_m = 1e-4;
    camera.static_world_from_camera = Eigen::Isometry3d::Identity();
    episode.path = "wall";
    episode.rig.cameras.push_back(camera);
    View view = testing::MakeView(camera.intrinsics, [](double, double) { return 1.0; }, 0);
    for (int v = 0; v < view.mask.height; ++v) {
      for (int u = 32; u < view.mask.width; ++u) view.mask.data[static_cast<size_t>(v) * view.mask.width + u] = 3;
    }
    views.push_back(view);
    mask_values[3].label = PointLabel::kRobot;
  }
  Episode episode;
  std::vector<View> views;
  std::map<int, MaskValue> mask_values;
};

TEST(Queries, SamplingSplitsForegroundAndBackgroundAndFollowsTheMasks) {
  const WallEpisode wall;
  TrackerOptions options;
  options.foreground_share = 0.75;
  const QuerySet q = SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 40);
  ASSERT_EQ(q.size(), 40);
  int foreground = 0;
  for (int i = 0; i < q.size(); ++i) {
    EXPECT_NEAR(q.point[i].z(), 1.0, 1e-3);
    if (q.foreground[i]) {
      ++foreground;
      EXPECT_EQ(q.segment[i], 3);
      EXPECT_EQ(q.label[i], static_cast<uint8_t>(PointLabel::kRobot));
      EXPECT_GT(q.point[i].x(), 0);
    } else {
      EXPECT_EQ(q.segment[i], 0);
      EXPECT_EQ(q.label[i], static_cast<uint8_t>(PointLabel::kBackground));
      EXPECT_LT(q.point[i].x(), 0);
    }
  }
  EXPECT_EQ(foreground, 30);
}

TEST(Queries, SamplingIsSeededAndSpreadsThePoints) {
  const WallEpisode wall;
  TrackerOptions options;
  const QuerySet a = SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 20);
  const QuerySet b = SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 20);
  EXPECT_EQ(a.point, b.point);
  options.seed = 9;
  EXPECT_NE(SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 20).point, a.point);
  // Farthest points: 15 foreground points on a 0.32 m x 0.48 m half wall keep more than 5 cm apart.
  double closest = 1e9;
  for (int i = 0; i < a.size(); ++i) {
    for (int j = 0; j < i; ++j) {
      if (a.foreground[i] == a.foreground[j]) closest = std::min(closest, (a.point[i] - a.point[j]).norm());
    }
  }
  EXPECT_GT(closest, 0.05);
}

TEST(Queries, TheWorkspaceAndTheDepthRangeLimitTheCandidates) {
  const WallEpisode wall;
  TrackerOptions options;
  options.workspace_max_m = {0.05, 1, 2};
  const QuerySet q = SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 20);
  ASSERT_EQ(q.size(), 20);
  for (const Vec3& p : q.point) EXPECT_LE(p.x(), 0.05);
  options = {};
  options.max_depth_m = 0.9;
  EXPECT_INPUT_ERROR(SampleQueries(wall.episode, wall.views, options, wall.mask_values, 0, 20),
                     "wall: query frame 0: expected pixels with valid depth inside the workspace, found none");
}

TEST(Queries, GivenQueriesTakeTheirSegmentsFromTheMasks) {
  const WallEpisode wall;
  const RayTable rays = RayTable::Compute(wall.episode.rig.cameras[0].intrinsics);
  Tracks tracks = Tracks::Zeros(1, 3);
  tracks.point(0, 0) = Eigen::Vector3f(0.1f, 0, 1);    // on mask 3
  tracks.point(0, 1) = Eigen::Vector3f(-0.1f, 0, 1);   // on the background
  tracks.point(0, 2) = Eigen::Vector3f(0.1f, 0, 1.02f);  // hidden 2 cm behind: the nearest same-label query's
  for (int n : {0, 2}) tracks.label[n] = static_cast<uint8_t>(PointLabel::kObject);
  tracks.label[1] = static_cast<uint8_t>(PointLabel::kBackground);
  QuerySet q = GivenQueries(tracks, 0);
  EXPECT_EQ(q.segment, std::vector<int>({-1, -1, -1}));
  EXPECT_EQ(q.foreground, std::vector<bool>({true, false, true}));
  const std::vector<RegistrationView> cameras = {{&wall.views[0], &wall.episode.rig.cameras[0].intrinsics, &rays}};
  AssignSegments(cameras, {0.003, 0.003, 0}, 0.03, &q);
  EXPECT_EQ(q.segment, std::vector<int>({3, 0, 3}));
}

}  // namespace
}  // namespace p4d::tracker
