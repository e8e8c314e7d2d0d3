#include "export/overlay.h"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

using testing::Sample;

constexpr int kLegendWidthPx = 300, kLegendHeightPx = 100;  // the legend's box at scale 2

TEST(RunOverlay, WritesAVideoFramePerEpisodeFrameAndDrawsVisiblePoints) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  const Tracks tracks = ReadTracks((Sample("synthetic_tabletop") / "gt_tracks.h5").string());
  const fs::path out = testing::TempDir();
  OverlayOptions options;
  options.trail_frames = 0;  // dots only, so the pixel under a visible point is the dot colour
  const OverlaySummary summary = RunOverlay(episode, tracks, options, out.string(), nullptr);
  ASSERT_EQ(summary.files.size(), 2u * (1 + 3));
  EXPECT_EQ(summary.files_written, 8);
  for (const std::string& file : summary.files) EXPECT_TRUE(fs::exists(file)) << file;

  EXPECT_EQ(summary.codec, "h264") << summary.fallback;
  cv::VideoCapture video((out / "cam0.mp4").string());
  ASSERT_TRUE(video.isOpened());
  cv::Mat frame;
  int frames = 0;
  while (video.read(frame)) {
    ++frames;
    EXPECT_EQ(frame.cols, 640);  // 320 x 240 doubled (scale 0 = auto)
    EXPECT_EQ(frame.rows, 480);
  }
  EXPECT_EQ(frames, episode.num_frames());

  // The last still (frame 11): a visible track's dot is plasma's top colour (BGR ~ 33, 249, 240) at its pixel.
  const cv::Mat still = cv::imread((out / "cam0_11.png").string());
  ASSERT_FALSE(still.empty());
  const RigCamera& camera = episode.rig.cameras[0];
  const Eigen::Isometry3d camera_from_world = camera.WorldFromCamera(episode.frames[11]).inverse();
  int checked = 0, matching = 0;
  for (int n = 0; n < tracks.num_points; ++n) {
    if (!tracks.is_visible_in(0, 11, n)) continue;
    const Eigen::Vector2d pixel =
        (camera.intrinsics.Project(camera_from_world * tracks.point(11, n).cast<double>()).array() + 0.5) * 2 - 0.5;
    if (pixel.x() < kLegendWidthPx && pixel.y() < kLegendHeightPx) continue;  // under the legend
    const cv::Vec3b bgr = still.at<cv::Vec3b>(static_cast<int>(std::lround(pixel.y())), static_cast<int>(std::lround(pixel.x())));
    ++checked;
    matching += std::abs(bgr[0] - 33) < 40 && std::abs(bgr[1] - 249) < 40 && std::abs(bgr[2] - 240) < 40;
  }
  EXPECT_GT(checked, 50);
  // (a few dots lie under the grey square of a hidden point drawn later)
  EXPECT_GT(matching, 0.9 * checked) << matching << " of " << checked;
  ASSERT_EQ(summary.cameras.size(), 2u);
  EXPECT_GT(summary.visible_drawn_fraction[0], 0.3);
  EXPECT_NEAR(summary.inside_fraction[0], 1.0, 0.05);

  // Started again: nothing is redone.
  EXPECT_EQ(RunOverlay(episode, tracks, options, out.string(), nullptr).files_written, 0);
}

TEST(RunOverlay, MjpegOnRequestScaleOneAndAllCamerasSideBySide) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  const Tracks tracks = ReadTracks((Sample("synthetic_tabletop") / "gt_tracks.h5").string());
  const fs::path out = testing::TempDir();
  OverlayOptions options;
  options.codec = VideoCodec::kMjpeg;
  options.scale = 1;
  options.num_stills = 0;
  options.side_by_side = true;
  const OverlaySummary summary = RunOverlay(episode, tracks, options, out.string(), nullptr);
  EXPECT_EQ(summary.codec, "mjpeg");
  EXPECT_TRUE(summary.fallback.empty());
  EXPECT_EQ(summary.files_written, 3);  // two cameras and all.avi
  cv::VideoCapture one((out / "cam0.avi").string()), all((out / "all.avi").string());
  cv::Mat frame;
  ASSERT_TRUE(one.read(frame));
  EXPECT_EQ(frame.cols, 320);
  ASSERT_TRUE(all.read(frame));
  EXPECT_EQ(frame.cols, 640);  // two 320 x 240 cameras side by side
  EXPECT_EQ(frame.rows, 240);
}

TEST(DrawnTracks, TheDrawnTracksAloneGiveTheSameVideosAndStills) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  const Tracks tracks = ReadTracks((Sample("synthetic_tabletop") / "gt_tracks.h5").string());
  OverlayOptions options;
  options.max_drawn_points = tracks.num_points / 3;  // a third, evenly spaced
  const Tracks drawn = DrawnTracks(tracks, options);
  ASSERT_EQ(drawn.num_points, options.max_drawn_points);
  ASSERT_EQ(drawn.num_frames, tracks.num_frames);
  drawn.Check("drawn");
  const int k = drawn.num_points * 2 / 3;  // the drawn track 2 / 3 along is track n of all the tracks
  const int n = static_cast<int>(static_cast<int64_t>(k) * tracks.num_points / drawn.num_points);
  EXPECT_EQ(drawn.point(7, k), tracks.point(7, n));
  EXPECT_EQ(drawn.is_visible(7, k), tracks.is_visible(7, n));
  EXPECT_EQ(drawn.camera_names, tracks.camera_names);
  if (!tracks.camera_names.empty()) EXPECT_EQ(drawn.visible_in(1, 7, k), tracks.visible_in(1, 7, n));
  const fs::path folder = testing::TempDir(), all = folder / "all", subset = folder / "subset";
  const OverlaySummary a = RunOverlay(episode, tracks, options, all.string(), nullptr);
  const OverlaySummary b = RunOverlay(episode, drawn, options, subset.string(), nullptr);
  EXPECT_EQ(a.visible_drawn_fraction, b.visible_drawn_fraction);
  EXPECT_EQ(a.inside_fraction, b.inside_fraction);
  ASSERT_EQ(a.files.size(), b.files.size());
  for (size_t f = 0; f < a.files.size(); ++f) {
    EXPECT_EQ(ReadFileToString(a.files[f]), ReadFileToString(b.files[f])) << a.files[f];
  }
  // Fewer tracks than max_drawn_points: all of them, unchanged.
  options.max_drawn_points = tracks.num_points + 5;
  EXPECT_EQ(DrawnTracks(tracks, options).points, tracks.points);
}

TEST(RunOverlay, RejectsTracksOfAnotherLength) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  Tracks tracks = Tracks::Zeros(5, 3);
  EXPECT_INPUT_ERROR(RunOverlay(episode, tracks, {}, testing::TempDir().string(), nullptr),
                     "expected 5 frames (as the tracks), found 12");
}

}  // namespace
}  // namespace p4d
