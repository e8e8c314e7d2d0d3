#include <cmath>
#include <cstring>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "geometry/rosbag/bag_messages.h"
#include "core/test_util.h"
#include "geometry/test_camera.h"

namespace p4d::rosbag_internal {
namespace {

TEST(BagMessages, ColourEncodingsAndRowPadding) {
  // 2 x 1 bgr8 with a 2-byte row padding.
  const uint8_t bytes[] = {1, 2, 3, 4, 5, 6, 0, 0};
  const ColorImage colour = DecodeColor({2, 1, "bgr8", false, 8, bytes, sizeof(bytes)}, "b: /t");
  EXPECT_EQ(colour.rgb, (std::vector<uint8_t>{3, 2, 1, 6, 5, 4}));
  EXPECT_INPUT_ERROR(DecodeColor({2, 1, "yuv420", false, 8, bytes, sizeof(bytes)}, "b: /t"),
                     "b: /t: encoding: expected a colour encoding");
  // 4:2:2, grey pixels (U = V = 128) in both byte orders: OpenCV's BT.601 video-range conversion, 1.164 (Y - 16).
  const uint8_t uyvy[] = {128, 50, 128, 200};
  EXPECT_EQ(DecodeColor({2, 1, "yuv422", false, 4, uyvy, 4}, "b: /t").rgb,
            (std::vector<uint8_t>{40, 40, 40, 214, 214, 214}));
  const uint8_t yuyv[] = {50, 128, 200, 128};
  EXPECT_EQ(DecodeColor({2, 1, "YUYV", false, 4, yuyv, 4}, "b: /t").rgb,
            (std::vector<uint8_t>{40, 40, 40, 214, 214, 214}));
  EXPECT_INPUT_ERROR(DecodeColor({3, 1, "rgb8", false, 8, bytes, sizeof(bytes)}, "b: /t"),  // too short
                     "b: /t: data: expected step >= 9 bytes and step x height bytes of data, found step 8, 8 bytes");
}

TEST(BagMessages, DepthInUnitsOrMetres) {
  const uint8_t little[] = {0xe8, 0x03, 0, 0};  // 1000, 0
  EXPECT_EQ(DecodeDepthM({2, 1, "16UC1", false, 4, little, 4}, 0.001, "w"), (std::vector<float>{1.0f, 0.0f}));
  const uint8_t big[] = {0x03, 0xe8};
  EXPECT_FLOAT_EQ(DecodeDepthM({1, 1, "mono16", true, 2, big, 2}, 0.0001, "w")[0], 0.1f);
  float metres[2] = {1.25f, NAN};
  uint8_t raw[8];
  std::memcpy(raw, metres, 8);
  EXPECT_EQ(DecodeDepthM({2, 1, "32FC1", false, 8, raw, 8}, 0.001, "w"), (std::vector<float>{1.25f, 0.0f}));
}

// The compressedDepth transport: 12-byte header (format, a, b), then a 16-bit PNG.
std::vector<uint8_t> CompressedDepth(const cv::Mat& values, float a, float b) {
  std::vector<uint8_t> png;
  cv::imencode(".png", values, png);
  std::vector<uint8_t> data(12 + png.size());
  const int32_t format = 0;
  std::memcpy(data.data(), &format, 4);
  std::memcpy(data.data() + 4, &a, 4);
  std::memcpy(data.data() + 8, &b, 4);
  std::copy(png.begin(), png.end(), data.begin() + 12);
  return data;
}

TEST(BagMessages, CompressedDepthValuesPngIsThePngOf16BitDepthOnly) {
  cv::Mat values(1, 2, CV_16UC1);
  values.at<uint16_t>(0, 0) = 1500;
  values.at<uint16_t>(0, 1) = 0;
  const std::vector<uint8_t> data = CompressedDepth(values, 0, 0);
  const std::string png = CompressedDepthValuesPng("16UC1; compressedDepth png", data.data(), data.size());
  EXPECT_EQ(png, std::string(data.begin() + 12, data.end()));  // the bytes after the header, as they arrived
  EXPECT_EQ(CompressedDepthValuesPng("mono16; compressedDepth png", data.data(), data.size()), png);
  // 32FC1 holds quantised inverse depth, not the written values; a header alone holds no PNG.
  EXPECT_EQ(CompressedDepthValuesPng("32FC1; compressedDepth png", data.data(), data.size()), "");
  EXPECT_EQ(CompressedDepthValuesPng("16UC1; compressedDepth png", data.data(), 12), "");
}

TEST(BagMessages, CompressedDepthRawAndInverseQuantised) {
  cv::Mat values(1, 2, CV_16UC1);
  values.at<uint16_t>(0, 0) = 1500;
  values.at<uint16_t>(0, 1) = 0;
  std::vector<uint8_t> data = CompressedDepth(values, 0, 0);
  int width = 0, height = 0;
  std::vector<float> depth =
      DecodeCompressedDepthM("16UC1; compressedDepth png", data.data(), data.size(), 0.001, &width, &height, "w");
  EXPECT_EQ(width, 2);
  EXPECT_FLOAT_EQ(depth[0], 1.5f);
  EXPECT_EQ(depth[1], 0.0f);
  // 32FC1: q = a / d + b with a = z0 (z0 + 1), b = 1 - a / max (image_transport's defaults z0 = 100, max = 10 m).
  const float a = 100.0f * 101.0f, b = 1.0f - a / 10.0f;
  values.at<uint16_t>(0, 0) = static_cast<uint16_t>(a / 2.0f + b);
  data = CompressedDepth(values, a, b);
  depth = DecodeCompressedDepthM("32FC1; compressedDepth png", data.data(), data.size(), 0.001, &width, &height, "w");
  EXPECT_NEAR(depth[0], 2.0f, 1e-3);
  EXPECT_EQ(depth[1], 0.0f);
  EXPECT_INPUT_ERROR(
      DecodeCompressedDepthM("32FC1; compressedDepth rvl", data.data(), data.size(), 0.001, &width, &height, "w"),
      "w: format: expected '16UC1; compressedDepth png' or '32FC1; compressedDepth png', found '32FC1; "
      "compressedDepth rvl'");
  EXPECT_INPUT_ERROR(
      DecodeCompressedDepthM("16UC1; compressedDepth png", data.data(), 12, 0.001, &width, &height, "w"),
      "w: data: expected a compressedDepth header and a PNG, found 12 bytes");
}

TEST(BagMessages, RegisteredDepthOfAShiftedCameraSeesTheSamePlane) {
  const CameraIntrinsics k = testing::CentredPinhole(64, 48, 60);
  // A fronto-parallel plane at 2 m seen by a depth camera 5 cm to the colour camera's right.
  std::vector<float> depth(64 * 48, 2.0f);
  Eigen::Isometry3d colour_from_depth = Eigen::Isometry3d::Identity();
  colour_from_depth.translation() = Eigen::Vector3d(0.05, 0, 0);
  const std::vector<float> registered = RegisterDepth(depth, k, k, colour_from_depth);
  int filled = 0;
  for (float z : registered) {
    if (z > 0) {
      EXPECT_NEAR(z, 2.0f, 1e-5);
      ++filled;
    }
  }
  // The plane shifts by fx * 0.05 / 2 = 1.5 px: the colour camera's leftmost 1-2 columns see no depth pixel.
  EXPECT_GE(filled, 62 * 48);
  EXPECT_LE(filled, 63 * 48);
  int64_t out_of_range = 0;
  const DepthImage quantised = QuantiseDepth({1.0f, 70.0f, 0.0f}, 3, 1, 0.001, &out_of_range);
  EXPECT_EQ(quantised.data, (std::vector<uint16_t>{1000, 0, 0}));
  EXPECT_EQ(out_of_range, 1);
}

}  // namespace
}  // namespace p4d::rosbag_internal
