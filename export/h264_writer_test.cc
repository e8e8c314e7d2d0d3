#include "export/h264_writer.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 65, kHeight = 49;  // odd: padded to 66 x 50
constexpr int kFrames = 7;

// Frame f: a grey ramp with a white square at (4 f, 10).
cv::Mat Frame(int f) {
  cv::Mat image(kHeight, kWidth, CV_8UC3);
  for (int y = 0; y < kHeight; ++y) image.row(y).setTo(cv::Scalar::all(2 * y));
  cv::rectangle(image, cv::Rect(4 * f, 10, 12, 12), cv::Scalar::all(255), cv::FILLED);
  return image;
}

std::string WriteVideo(const fs::path& path, const std::string& preset) {
  H264Writer writer(path.string(), 10, kWidth, kHeight, preset, 23);
  for (int f = 0; f < kFrames; ++f) {
    const cv::Mat image = Frame(f);
    writer.Write(image.data, image.step);
  }
  writer.Finish();
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(H264Writer, WritesEveryFrameAtItsRateAndTheSameBytesEachTime) {
  ASSERT_TRUE(H264Available());
  const fs::path out = testing::TempDir();
  const std::string first = WriteVideo(out / "a.mp4", "veryfast");
  EXPECT_EQ(WriteVideo(out / "b.mp4", "veryfast"), first);
  cv::VideoCapture video((out / "a.mp4").string());
  ASSERT_TRUE(video.isOpened());
  EXPECT_DOUBLE_EQ(video.get(cv::CAP_PROP_FPS), 10);
  cv::Mat decoded;
  int frames = 0;
  while (video.read(decoded)) {
    EXPECT_EQ(decoded.cols, kWidth + 1);
    EXPECT_EQ(decoded.rows, kHeight + 1);
    // The square is where it was drawn (lossy, so compared as a mean brightness).
    const double inside = cv::mean(decoded(cv::Rect(4 * frames + 2, 12, 8, 8)))[0];
    EXPECT_GT(inside, 200) << frames;
    ++frames;
  }
  EXPECT_EQ(frames, kFrames);
}

TEST(H264Writer, AnotherPresetWritesAnotherStream) {
  const fs::path out = testing::TempDir();
  EXPECT_NE(WriteVideo(out / "fast.mp4", "ultrafast"), WriteVideo(out / "slow.mp4", "medium"));
}

TEST(H264Writer, RefusesAFolderItCannotWriteIn) {
  EXPECT_INPUT_ERROR(H264Writer((testing::TempDir() / "missing" / "v.mp4").string(), 10, kWidth, kHeight,
                                "veryfast", 23),
                     "v.mp4: file: expected a writable H.264 video, found cannot open");
}

}  // namespace
}  // namespace p4d
