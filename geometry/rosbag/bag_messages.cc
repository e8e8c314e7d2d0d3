#include "geometry/rosbag/bag_messages.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace p4d::rosbag_internal {
namespace {

// Images larger than this many pixels are refused before any allocation (the episode readers' limit).
constexpr int64_t kMaxPixels = int64_t{1} << 28;
// The compressedDepth transport's header before the PNG: int32 format, float32 depthParam[2].
constexpr size_t kCompressedDepthHeaderBytes = 12;
// Colour and depth focal lengths this close (relative) are one resolution: each depth pixel lands on one pixel.
constexpr double kSameResolution = 1e-3;

void CheckSize(const RawImage& image, int bytes_per_pixel, const std::string& where) {
  const int64_t pixels = int64_t{image.width} * image.height;
  if (image.width <= 0 || image.height <= 0 || pixels > kMaxPixels) {
    throw InputError(where, "width x height", "an image of 1 to 2^28 pixels",
                     std::to_string(image.width) + " x " + std::to_string(image.height));
  }
  const int64_t row = int64_t{image.width} * bytes_per_pixel;
  if (image.step < row || static_cast<uint64_t>(image.step) * (image.height - 1) + row > image.size) {
    throw InputError(where, "data", "step >= " + std::to_string(row) + " bytes and step x height bytes of data",
                     "step " + std::to_string(image.step) + ", " + std::to_string(image.size) + " bytes");
  }
}

// Bytes per pixel of a colour encoding, 0 for another. The packed 4:2:2 encodings (ROS's yuv422 = UYVY, and
// YUYV = yuv422_yuy2, as librealsense writes them) take 2.
int ColourChannels(const std::string& encoding) {
  if (encoding == "rgb8" || encoding == "bgr8") return 3;
  if (encoding == "rgba8" || encoding == "bgra8") return 4;
  if (encoding == "mono8" || encoding == "8UC1") return 1;
  if (encoding == "yuv422" || encoding == "uyvy" || encoding == "UYVY" || encoding == "yuv422_yuy2" ||
      encoding == "yuyv" || encoding == "YUYV") {
    return 2;
  }
  return 0;
}

// A packed 4:2:2 image (even width) as RGB.
ColorImage DecodeYuv422(const RawImage& image, const std::string& where) {
  if (image.width % 2 != 0)
    throw InputError(where, "width", "an even width (4:2:2 pixel pairs)", std::to_string(image.width));
  const bool uyvy = image.encoding == "yuv422" || image.encoding == "uyvy" || image.encoding == "UYVY";
  const cv::Mat packed(image.height, image.width, CV_8UC2, const_cast<uint8_t*>(image.data), image.step);
  ColorImage colour;
  colour.width = image.width;
  colour.height = image.height;
  colour.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
  cv::Mat rgb(image.height, image.width, CV_8UC3, colour.rgb.data());
  cv::cvtColor(packed, rgb, uyvy ? cv::COLOR_YUV2RGB_UYVY : cv::COLOR_YUV2RGB_YUYV);
  return colour;
}

}  // namespace

void CheckColourEncoding(const std::string& encoding, bool compressed, const std::string& where) {
  if (compressed) {
    if (encoding.find("jpeg") == std::string::npos && encoding.find("jpg") == std::string::npos &&
        encoding.find("png") == std::string::npos) {
      throw InputError(where, "format", "a jpeg or png compressed image", "'" + encoding + "'");
    }
  } else if (ColourChannels(encoding) == 0) {
    throw InputError(where, "encoding", "a colour encoding (rgb8, bgr8, rgba8, bgra8, mono8, yuv422, yuyv)",
                     "'" + encoding + "'");
  }
}

void CheckDepthEncoding(const std::string& encoding, bool compressed, const std::string& where) {
  const std::string base = encoding.substr(0, encoding.find(';'));
  const bool known = base == "16UC1" || base == "mono16" || base == "32FC1";
  if (compressed &&
      (!known || encoding.find("compressedDepth") == std::string::npos || encoding.find("rvl") != std::string::npos)) {
    throw InputError(where, "format", "'16UC1; compressedDepth png' or '32FC1; compressedDepth png'",
                     "'" + encoding + "'");
  }
  if (!compressed && (!known || base != encoding)) {
    throw InputError(where, "encoding", "a depth encoding (16UC1, mono16, 32FC1)", "'" + encoding + "'");
  }
}

ColorImage DecodeColor(const RawImage& image, const std::string& where) {
  const int channels = ColourChannels(image.encoding);
  CheckColourEncoding(image.encoding, false, where);
  CheckSize(image, channels, where);
  if (channels == 2) return DecodeYuv422(image, where);
  const bool bgr = image.encoding[0] == 'b';
  ColorImage colour;
  colour.width = image.width;
  colour.height = image.height;
  colour.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
  for (int v = 0; v < image.height; ++v) {
    const uint8_t* row = image.data + static_cast<size_t>(v) * image.step;
    uint8_t* out = colour.rgb.data() + static_cast<size_t>(v) * image.width * 3;
    for (int u = 0; u < image.width; ++u) {
      const uint8_t* p = row + static_cast<size_t>(u) * channels;
      if (channels == 1) {
        out[3 * u] = out[3 * u + 1] = out[3 * u + 2] = p[0];
      } else {
        out[3 * u] = bgr ? p[2] : p[0];
        out[3 * u + 1] = p[1];
        out[3 * u + 2] = bgr ? p[0] : p[2];
      }
    }
  }
  return colour;
}

std::vector<float> DecodeDepthM(const RawImage& image, double unit_m, const std::string& where) {
  CheckDepthEncoding(image.encoding, false, where);
  const bool is_16 = image.encoding == "16UC1" || image.encoding == "mono16";
  CheckSize(image, is_16 ? 2 : 4, where);
  std::vector<float> depth(static_cast<size_t>(image.width) * image.height, 0.0f);
  for (int v = 0; v < image.height; ++v) {
    const uint8_t* row = image.data + static_cast<size_t>(v) * image.step;
    for (int u = 0; u < image.width; ++u) {
      float metres = 0;
      if (is_16) {
        const uint8_t* p = row + 2 * u;
        const uint16_t value = image.big_endian ? uint16_t(p[0] << 8 | p[1]) : uint16_t(p[1] << 8 | p[0]);
        metres = static_cast<float>(value * unit_m);
      } else {
        uint8_t bytes[4];
        std::memcpy(bytes, row + 4 * u, 4);
        if (image.big_endian) std::reverse(bytes, bytes + 4);
        std::memcpy(&metres, bytes, 4);
        if (!std::isfinite(metres) || metres < 0) metres = 0;
      }
      depth[static_cast<size_t>(v) * image.width + u] = metres;
    }
  }
  return depth;
}

std::vector<float> DecodeCompressedDepthM(const std::string& format, const uint8_t* data, size_t size, double unit_m,
                                          int* width, int* height, const std::string& where) {
  CheckDepthEncoding(format, true, where);
  const std::string encoding = format.substr(0, format.find(';'));
  const bool is_16 = encoding == "16UC1" || encoding == "mono16";
  if (size <= kCompressedDepthHeaderBytes) {
    throw InputError(where, "data", "a compressedDepth header and a PNG", std::to_string(size) + " bytes");
  }
  float quant_a = 0, quant_b = 0;
  std::memcpy(&quant_a, data + 4, 4);
  std::memcpy(&quant_b, data + 8, 4);
  const cv::Mat bytes(1, static_cast<int>(size - kCompressedDepthHeaderBytes), CV_8UC1,
                      const_cast<uint8_t*>(data + kCompressedDepthHeaderBytes));
  const cv::Mat png = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (png.empty() || png.type() != CV_16UC1) {
    throw InputError(where, "data", "a 16-bit single-channel PNG after the compressedDepth header",
                     png.empty() ? "undecodable bytes" : "another image type");
  }
  if (!is_16 && !(std::isfinite(quant_a) && std::isfinite(quant_b) && quant_a > 0)) {
    throw InputError(where, "depthParam", "finite quantisation parameters a > 0, b", "a = " + std::to_string(quant_a));
  }
  *width = png.cols;
  *height = png.rows;
  std::vector<float> depth(static_cast<size_t>(png.cols) * png.rows, 0.0f);
  for (int v = 0; v < png.rows; ++v) {
    for (int u = 0; u < png.cols; ++u) {
      const uint16_t q = png.at<uint16_t>(v, u);
      float metres = 0;
      if (is_16) {
        metres = static_cast<float>(q * unit_m);
      } else if (q != 0 && q > quant_b) {  // inverse depth: q = a / depth + b
        metres = quant_a / (static_cast<float>(q) - quant_b);
      }
      depth[static_cast<size_t>(v) * png.cols + u] = metres;
    }
  }
  return depth;
}

std::string CompressedDepthValuesPng(const std::string& format, const uint8_t* data, size_t size) {
  const std::string encoding = format.substr(0, format.find(';'));
  if ((encoding != "16UC1" && encoding != "mono16") || size <= kCompressedDepthHeaderBytes) return "";
  return std::string(reinterpret_cast<const char*>(data) + kCompressedDepthHeaderBytes,
                     size - kCompressedDepthHeaderBytes);
}

DepthImage QuantiseDepth(const std::vector<float>& depth_m, int width, int height, double scale_m,
                         int64_t* out_of_range) {
  DepthImage image;
  image.width = width;
  image.height = height;
  image.data.assign(depth_m.size(), 0);
  for (size_t i = 0; i < depth_m.size(); ++i) {
    if (!(depth_m[i] > 0)) continue;
    const double units = std::round(depth_m[i] / scale_m);
    if (units > std::numeric_limits<uint16_t>::max()) {
      ++*out_of_range;
      continue;
    }
    image.data[i] = static_cast<uint16_t>(units);
  }
  return image;
}

std::vector<float> RegisterDepth(const std::vector<float>& depth_m, const CameraIntrinsics& depth_camera,
                                 const CameraIntrinsics& colour_camera, const Eigen::Isometry3d& colour_from_depth) {
  const int W = colour_camera.width, H = colour_camera.height;
  std::vector<float> out(static_cast<size_t>(W) * H, 0.0f);
  // A depth pixel covers about this many colour pixels across: splat a block that size.
  const double scale = std::max(colour_camera.fx / depth_camera.fx, colour_camera.fy / depth_camera.fy);
  const int half = scale > 1 + kSameResolution ? static_cast<int>(std::ceil((scale - 1) / 2)) : 0;
  for (int v = 0; v < depth_camera.height; ++v) {
    for (int u = 0; u < depth_camera.width; ++u) {
      const float z = depth_m[static_cast<size_t>(v) * depth_camera.width + u];
      Eigen::Vector3d ray;
      if (!(z > 0) || !depth_camera.PixelToRay(Eigen::Vector2d(u, v), &ray)) continue;
      const Eigen::Vector3d p = colour_from_depth * (ray * z);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d pixel = colour_camera.Project(p);
      const int cu = static_cast<int>(std::lround(pixel.x())), cv = static_cast<int>(std::lround(pixel.y()));
      const float depth = static_cast<float>(p.z());
      for (int y = std::max(0, cv - half); y <= std::min(H - 1, cv + half); ++y) {
        for (int x = std::max(0, cu - half); x <= std::min(W - 1, cu + half); ++x) {
          float& target = out[static_cast<size_t>(y) * W + x];
          if (target == 0 || depth < target) target = depth;
        }
      }
    }
  }
  return out;
}

}  // namespace p4d::rosbag_internal
