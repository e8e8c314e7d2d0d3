// Calibration videos: caliscope's timestamps file, frames paired by time, and the target detected in a video read
// frame by frame.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "calib/detect_episode.h"
#include "calib/target.h"
#include "calib/video_sync.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

TEST(VideoSync, ReadsCaliscopeTimestampsPerCamera) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "timestamps.csv",
                     "sync_index,cam_id,frame_time\n26,1,123.33\n26,0,123.34\n27,0,123.50\n27,1,123.49\n28,1,123.66\n");
  const std::map<int, std::vector<double>> times = ReadCaliscopeTimestamps((dir / "timestamps.csv").string());
  ASSERT_EQ(times.size(), 2u);
  EXPECT_EQ(times.at(0), (std::vector<double>{123.34, 123.50}));
  EXPECT_EQ(times.at(1), (std::vector<double>{123.33, 123.49, 123.66}));
}

TEST(VideoSync, BadTimestampFilesNameTheLine) {
  const auto dir = testing::TempDir();
  auto read = [&](const std::string& text) {
    testing::WriteText(dir / "bad.csv", text);
    return ReadCaliscopeTimestamps((dir / "bad.csv").string());
  };
  EXPECT_INPUT_ERROR(read("frame,time_s\n0,0.1\n"), "line 1: header: expected sync_index,cam_id,frame_time");
  EXPECT_INPUT_ERROR(read("sync_index,cam_id,frame_time\n1,0\n"), "line 2: row: expected sync_index, cam_id");
  EXPECT_INPUT_ERROR(read("sync_index,cam_id,frame_time\n1,-1,0.5\n"), "line 2: cam_id: expected an integer >= 0");
  EXPECT_INPUT_ERROR(read("sync_index,cam_id,frame_time\n1,0,zero\n"), "line 2");
  EXPECT_INPUT_ERROR(read("sync_index,cam_id,frame_time\n"), "rows: expected at least one frame");
}

TEST(VideoSync, ReadsPlainPerCameraFrameTimes) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "cam_0.csv", "frame, time_s\n0, 10.0\n1, 10.034\n2, 10.067\n");
  EXPECT_EQ(ReadFrameTimes((dir / "cam_0.csv").string()), (std::vector<double>{10.0, 10.034, 10.067}));
  auto read = [&](const std::string& text) {
    testing::WriteText(dir / "bad.csv", text);
    return ReadFrameTimes((dir / "bad.csv").string());
  };
  EXPECT_INPUT_ERROR(read("sync_index,cam_id,frame_time\n0,0,0.1\n"), "line 1: header: expected frame,time_s");
  EXPECT_INPUT_ERROR(read("frame,time_s\n0\n"), "line 2: row: expected frame, time_s, found 1 numbers");
  EXPECT_INPUT_ERROR(read("frame,time_s\n1,0.5\n"), "line 2: frame: expected 0 (one row per frame of the video");
  EXPECT_INPUT_ERROR(read("frame,time_s\n0,inf\n"), "line 2: time_s: expected seconds");
  EXPECT_INPUT_ERROR(read("frame,time_s\n"), "rows: expected at least one frame (frame, time_s)");
}

TEST(VideoSync, PairsFramesWithinTheToleranceAndSamples) {
  // Camera 1 starts later and misses one of camera 0's frames; camera 0's third frame has no partner.
  const std::vector<std::vector<double>> times = {{0.00, 0.17, 0.33, 0.50, 0.67}, {0.171, 0.505, 0.66}};
  VideoSyncOptions options;
  options.sync_tolerance_s = 0.02;
  const std::vector<std::vector<int64_t>> numbers = PairFramesByTime(times, options);
  EXPECT_EQ(numbers[0], (std::vector<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(numbers[1], (std::vector<int64_t>{1, 3, 4}));
  options.frame_step = 2;
  const std::vector<std::vector<int64_t>> sampled = PairFramesByTime(times, options);
  EXPECT_EQ(sampled[0], (std::vector<int64_t>{0, -1, 2, -1, 4}));
  EXPECT_EQ(sampled[1], (std::vector<int64_t>{-1, -1, 4}));
  options.sync_tolerance_s = 0;
  EXPECT_INPUT_ERROR(PairFramesByTime(times, options), "VideoSyncOptions.sync_tolerance_s = 0");
  EXPECT_EQ(CaliscopeCameraId("left", "videos/cam_12.mp4"), 12);
  EXPECT_EQ(CaliscopeCameraId("cam3", "videos/left.mp4"), 3);
  EXPECT_EQ(CaliscopeCameraId("left", "videos/left.mp4"), -1);
}

// Frames of the test video and how many of them hold the board.
constexpr int kVideoFrames = 6;

TEST(EpisodeDetector, DetectsTheTargetInAVideoFrameByFrame) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "charuco.yaml", "format_version: 1\ntype: charuco\nrows: 5\ncols: 4\n"
                                           "square_size_m: 0.03\nmarker_size_m: 0.02\ndictionary: DICT_4X4_50\n"
                                           "margin_m: 0.01\n");
  const CalibrationTarget target = ReadTarget((dir / "charuco.yaml").string());
  const ColorImage drawing = DrawTarget(target, 2000);  // 280 x 340 px
  cv::Mat board(drawing.height, drawing.width, CV_8UC3, const_cast<uint8_t*>(drawing.rgb.data()));
  const std::string video = (dir / "board.avi").string();
  constexpr double kFps = 10;
  const cv::Size size(640, 480);
  cv::VideoWriter writer(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps, size);
  ASSERT_TRUE(writer.isOpened());
  for (int i = 0; i < kVideoFrames; ++i) {
    cv::Mat frame(size, CV_8UC3, cv::Scalar::all(128));
    if (i != 2) board.copyTo(frame(cv::Rect(40 + 30 * i, 60, board.cols, board.rows)));  // frame 2 without it
    writer.write(frame);
  }
  writer.release();
  EpisodeDetector detector(target, {});
  const std::vector<int64_t> numbers = {10, 11, 12, -1, 14, 15};  // frame 3 skipped
  const CameraDetections found = detector.DetectVideo("cam", video, numbers, nullptr);
  EXPECT_EQ(found.camera.width, 640);
  EXPECT_EQ(found.counts.images, 5);
  EXPECT_EQ(found.counts.images_with_target, 4);
  ASSERT_EQ(found.camera.views.size(), 5u);
  EXPECT_EQ(found.camera.views[3].frame, 14);
  EXPECT_EQ(found.camera.views[3].observation.point_ids.size(), 12u);
  EXPECT_TRUE(found.camera.views[2].observation.empty());
  EXPECT_INPUT_ERROR(detector.DetectVideo("cam", video, std::vector<int64_t>{0, 1, 2}, nullptr),
                     "frames: expected 3");
  const CameraDetections every = detector.DetectVideoEvery("cam", video, 2, nullptr);  // frames 0, 2, 4
  ASSERT_EQ(every.camera.views.size(), 3u);
  EXPECT_EQ(every.camera.views[2].frame, 4);
  EXPECT_TRUE(every.camera.views[1].observation.empty());
  EXPECT_INPUT_ERROR(detector.DetectVideo("cam", (dir / "none.mp4").string(), std::vector<int64_t>{0}, nullptr),
                     "video: expected a video OpenCV's FFmpeg backend reads");
}

}  // namespace
}  // namespace p4d
