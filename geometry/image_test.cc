#include "geometry/image.h"

#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/test_util.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;

// A frame with texture (a gradient and a hash pattern): PNG levels give files of different sizes.
ColorImage TexturedColour(int width, int height) {
  ColorImage image{width, height, std::vector<uint8_t>(static_cast<size_t>(width) * height * 3)};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      uint8_t* p = &image.rgb[(static_cast<size_t>(v) * width + u) * 3];
      p[0] = static_cast<uint8_t>(u);
      p[1] = static_cast<uint8_t>(v * 3);
      p[2] = static_cast<uint8_t>((u * 7 + v * 13) % 64 + ((u / 8 + v / 8) % 2) * 128);
    }
  }
  return image;
}

DepthImage SmoothDepth(int width, int height) {
  DepthImage image{width, height, std::vector<uint16_t>(static_cast<size_t>(width) * height)};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      image.data[static_cast<size_t>(v) * width + u] = static_cast<uint16_t>(800 + u + 2 * v);
    }
  }
  return image;
}

// A JPEG of the pick sample (colour, 4:2:0).
const std::string kSampleJpeg = "tabletop_pick/front/rgb/000003.jpg";

TEST(JpegDecoding, SamePixelsAsOpenCv) {
  const std::string path = testing::Sample(kSampleJpeg).string();
  const std::string bytes = ReadFileToString(path);
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat bgr = cv::imdecode(buffer, cv::IMREAD_UNCHANGED), rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const ColorImage colour = LoadColorImage(path);
  ASSERT_EQ(colour.width, rgb.cols);
  ASSERT_EQ(colour.height, rgb.rows);
  EXPECT_EQ(colour.rgb, std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3));
  const cv::Mat luma = cv::imdecode(buffer, cv::IMREAD_GRAYSCALE);
  const GreyImage grey = LoadGreyImage(path);
  EXPECT_EQ(grey.data, std::vector<uint8_t>(luma.data, luma.data + luma.total()));
}

// `bytes` with `count` seeded random bytes in the middle of the entropy-coded data (after the start of scan).
std::string WithRandomScanBytes(std::string bytes, size_t count, unsigned seed) {
  const size_t sos = bytes.find("\xff\xda");
  const size_t start = sos + 2 + ((static_cast<uint8_t>(bytes[sos + 2]) << 8) | static_cast<uint8_t>(bytes[sos + 3]));
  const size_t at = start + (bytes.size() - 2 - start) / 2;
  std::mt19937 random(seed);
  for (size_t i = 0; i < count; ++i) bytes[at + i] = static_cast<char>(random() & 0xFF);
  return bytes;
}

TEST(JpegDecoding, CorruptDataIsCountedNotPrinted) {
  const std::string good = ReadFileToString(testing::Sample(kSampleJpeg).string());
  const fs::path dir = testing::TempDir();
  constexpr size_t kCorruptBytes = 400;
  const int64_t before = CorruptJpegFramesDecoded().files;
  int decoded = 0, refused = 0;
  for (unsigned seed = 0; seed < 8; ++seed) {
    const std::string path = (dir / ("corrupt_" + std::to_string(seed) + ".jpg")).string();
    WriteFileAtomically(path, WithRandomScanBytes(good, kCorruptBytes, seed));
    ::testing::internal::CaptureStderr();
    try {
      const ColorImage image = LoadColorImage(path);
      EXPECT_EQ(image.width * image.height * 3, static_cast<int>(image.rgb.size()));
      ++decoded;
    } catch (const InputError& e) {  // data libjpeg cannot decode at all
      EXPECT_NE(std::string(e.what()).find(path + ": image: expected a decodable PNG or JPEG, found a corrupt JPEG ("),
                std::string::npos)
          << e.what();
      ++refused;
    }
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  }
  EXPECT_GT(decoded, 0);
  EXPECT_GT(refused, 0);
  const CorruptJpegFrames corrupt = CorruptJpegFramesDecoded();
  EXPECT_EQ(corrupt.files - before, decoded);
  EXPECT_NE(corrupt.first.find("Corrupt JPEG data"), std::string::npos) << corrupt.first;
  LoadColorImage(testing::Sample(kSampleJpeg).string());  // a clean frame is not counted
  EXPECT_EQ(CorruptJpegFramesDecoded().files, corrupt.files);
}

TEST(PngOptions, DefaultIsTheFastLevelAndCheckTakesZeroToNine) {
  PngOptions options;
  EXPECT_EQ(options.png_compression, kPngCompressionDefault);
  EXPECT_EQ(kPngCompressionDefault, kPngCompressionFast);
  for (int level = kPngCompressionStored; level <= kPngCompressionSmallest; ++level) {
    options.png_compression = level;
    EXPECT_NO_THROW(options.Check()) << level;
  }
  options.png_compression = 10;
  EXPECT_INPUT_ERROR(options.Check(), "PngOptions.png_compression = 10 (must be in [0, 9])");
  options.png_compression = -1;
  EXPECT_INPUT_ERROR(options.Check(), "PngOptions.png_compression = -1 (must be in [0, 9])");
}

TEST(PngLevels, EveryLevelDecodesToTheSamePixelsAndRewritesTheSameBytes) {
  const fs::path dir = testing::TempDir();
  const ColorImage colour = TexturedColour(96, 64);
  const DepthImage depth = SmoothDepth(96, 64);
  LabelImage labels{96, 64, std::vector<uint16_t>(96 * 64, 0)};
  for (size_t i = 0; i < labels.data.size(); ++i) labels.data[i] = static_cast<uint16_t>(i % 96 < 40 ? 0 : 300);
  for (int level : {kPngCompressionStored, kPngCompressionFast, kPngCompressionSmallest}) {
    const std::string name = std::to_string(level);
    SaveColorPng(colour, (dir / ("c" + name + ".png")).string(), level);
    SaveDepthPng(depth, (dir / ("d" + name + ".png")).string(), level);
    SaveLabelPng(labels, (dir / ("l" + name + ".png")).string(), level);
    EXPECT_EQ(LoadColorImage((dir / ("c" + name + ".png")).string()).rgb, colour.rgb) << level;
    EXPECT_EQ(LoadDepthImage((dir / ("d" + name + ".png")).string()).data, depth.data) << level;
    EXPECT_EQ(LoadLabelImage((dir / ("l" + name + ".png")).string()).data, labels.data) << level;
    // Deterministic: the same image at the same level is the same file.
    SaveColorPng(colour, (dir / "again.png").string(), level);
    EXPECT_EQ(ReadFileToString((dir / "again.png").string()), ReadFileToString((dir / ("c" + name + ".png")).string()));
  }
  // The level reaches the encoder: 0 stores, 9 is the smallest.
  for (const char* kind : {"c", "d", "l"}) {
    const auto size = [&](int level) { return fs::file_size(dir / (kind + std::to_string(level) + ".png")); };
    EXPECT_GT(size(kPngCompressionStored), size(kPngCompressionFast)) << kind;
    EXPECT_GE(size(kPngCompressionFast), size(kPngCompressionSmallest)) << kind;
  }
  // The writers' default is the fast level, byte for byte.
  SaveColorPng(colour, (dir / "default_c.png").string());
  SaveDepthPng(depth, (dir / "default_d.png").string());
  SaveLabelPng(labels, (dir / "default_l.png").string());
  for (const char* kind : {"c", "d", "l"}) {
    EXPECT_EQ(ReadFileToString((dir / (std::string("default_") + kind + ".png")).string()),
              ReadFileToString((dir / (kind + std::to_string(kPngCompressionFast) + ".png")).string()))
        << kind;
  }
  fs::remove_all(dir);
}

// Masks at the fast level go through OpenCV's own fast path (no level given: the "sub" filter on every row, zlib's
// run-length strategy at level 1), not libpng's adaptive filters that other images get at level 1.
TEST(PngLevels, MasksAtTheFastLevelAreWrittenByOpenCvsRunLengthPath) {
  const fs::path dir = testing::TempDir();
  LabelImage labels{320, 240, std::vector<uint16_t>(320 * 240, 0)};
  for (int v = 0; v < labels.height; ++v) {
    for (int u = 0; u < labels.width; ++u) {
      if (u > 40 && u < 120 && v > 30 && v < 200) labels.data[v * labels.width + u] = 1;
      if ((u - 220) * (u - 220) + (v - 120) * (v - 120) < 50 * 50) labels.data[v * labels.width + u] = 2;
    }
  }
  const std::string path = (dir / "mask.png").string();
  SaveLabelPng(labels, path, kPngCompressionFast);
  EXPECT_EQ(LoadLabelImage(path).data, labels.data);
  cv::Mat labels8;
  cv::Mat(labels.height, labels.width, CV_16UC1, labels.data.data()).convertTo(labels8, CV_8U);
  std::vector<uchar> runs, adaptive;
  ASSERT_TRUE(cv::imencode(".png", labels8, runs));
  ASSERT_TRUE(cv::imencode(".png", labels8, adaptive, {cv::IMWRITE_PNG_COMPRESSION, kPngCompressionFast}));
  const std::string written = ReadFileToString(path);
  EXPECT_EQ(written, std::string(runs.begin(), runs.end()));
  EXPECT_NE(written, std::string(adaptive.begin(), adaptive.end()));
  // Other levels keep the level asked for (adaptive filters).
  SaveLabelPng(labels, path, kPngCompressionSmallest);
  ASSERT_TRUE(cv::imencode(".png", labels8, adaptive, {cv::IMWRITE_PNG_COMPRESSION, kPngCompressionSmallest}));
  EXPECT_EQ(ReadFileToString(path), std::string(adaptive.begin(), adaptive.end()));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p4d
