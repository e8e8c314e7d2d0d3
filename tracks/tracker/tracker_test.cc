#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/episode.h"
#include "tracks/metrics.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace {

// The analytic sample (exact ray-cast depth, a sliding box, a moving sphere, one distorted camera): tracking the
// ground truth's own queries beats the frozen baseline clearly, and background points stay exactly still.
TEST(RunTrack, FollowsTheSyntheticSampleAndKeepsTheBackgroundStill) {
  const Episode episode = OpenEpisode("samples/synthetic_tabletop");
  const Tracks gt = ReadTracks("samples/synthetic_tabletop/gt_tracks.h5");
  const TrackerResult result = RunTrack({episode, &gt}, {}, nullptr);
  ASSERT_EQ(result.tracks.num_points, gt.num_points);
  ASSERT_EQ(result.tracks.num_frames, gt.num_frames);
  EXPECT_EQ(result.summary.background_drift_m, 0.0);
  const EvalResult tracked = RunEval(gt, result.tracks, episode.rig, {});
  Tracks frozen = gt;
  for (int t = 0; t < gt.num_frames; ++t) {
    for (int n = 0; n < gt.num_points; ++n) frozen.point(t, n) = gt.point(0, n);
  }
  frozen.camera_names.clear();
  frozen.visible_per_camera.clear();
  std::fill(frozen.visible.begin(), frozen.visible.end(), 1);
  const EvalResult baseline = RunEval(gt, frozen, episode.rig, {});
  std::printf("synthetic sample: 3D-AJ %.3f (frozen %.3f), OA %.3f\n", tracked.camera_mean.average_jaccard,
              baseline.camera_mean.average_jaccard, tracked.camera_mean.occlusion_accuracy);
  EXPECT_GT(tracked.camera_mean.average_jaccard, baseline.camera_mean.average_jaccard + 0.15);
  EXPECT_GT(tracked.camera_mean.occlusion_accuracy, 0.7);  // measured 0.751 (3D-AJ 0.569, frozen 0.277)
}

// The pick sample's masks are per body (masks.yaml): with rigid parts (the default, "auto") each body's points move
// as one, registered to the body's masked depth; tracked alone, points drift and lose their visibility.
TEST(RunTrack, RigidPartsFromInstanceMasksBeatPointsTrackedAlone) {
  const Episode episode = OpenEpisode("samples/tabletop_pick");
  const Tracks gt = ReadTracks("samples/tabletop_pick/gt_tracks.h5");
  const TrackerResult parts = RunTrack({episode, &gt}, {}, nullptr);
  TrackerOptions alone;
  alone.parts = PartsMode::kNone;
  const TrackerResult points = RunTrack({episode, &gt}, alone, nullptr);
  EXPECT_GE(parts.summary.parts, 8);
  EXPECT_EQ(points.summary.parts, 0);
  const double with_parts = RunEval(gt, parts.tracks, episode.rig, {}).camera_mean.average_jaccard;
  const double without = RunEval(gt, points.tracks, episode.rig, {}).camera_mean.average_jaccard;
  std::printf("pick sample 3D-AJ: rigid parts %.3f, points alone %.3f\n", with_parts, without);
  EXPECT_GT(with_parts, without + 0.15);  // measured 0.824 vs 0.605
  EXPECT_LT(parts.summary.depth_noise_at_1m_m, 1e-4);  // clean renders: no depth noise
}

TEST(RunTrack, SampledQueriesRespectTheForegroundShareAndAreSeeded) {
  const Episode episode = OpenEpisode("samples/synthetic_tabletop");
  TrackerOptions options;
  options.num_points = 200;
  options.foreground_share = 0.5;
  const TrackerResult a = RunTrack({episode}, options, nullptr);
  const TrackerResult b = RunTrack({episode}, options, nullptr);
  EXPECT_EQ(a.summary.points, 200);
  EXPECT_EQ(a.summary.foreground_points, 100);
  EXPECT_EQ(a.tracks.points, b.tracks.points);
  options.seed = 3;
  EXPECT_NE(RunTrack({episode}, options, nullptr).tracks.points, a.tracks.points);
}

TEST(RunTrack, BadOptionsAndQueriesAreInputErrors) {
  const Episode episode = OpenEpisode("samples/synthetic_tabletop");
  TrackerOptions options;
  options.lk_window_px = 14;
  EXPECT_INPUT_ERROR((RunTrack({episode}, options, nullptr)), "TrackerOptions.lk_window_px = 14");
  options = {};
  options.query_frames = {99};
  EXPECT_INPUT_ERROR((RunTrack({episode}, options, nullptr)), "TrackerOptions.query_frames = 99");
  Tracks queries = ReadTracks("samples/synthetic_tabletop/gt_tracks.h5");
  queries.query_frame[3] = 20;
  EXPECT_INPUT_ERROR((RunTrack({episode, &queries}, {}, nullptr)), "query_frame: expected frame indices in [0, 12)");
}

}  // namespace
}  // namespace p4d
