// Plain image containers and their loading with validation. OpenCV stays in the .cc file: these are simple
// row-major buffers that any later stage can wrap without copying (cv::Mat(height, width, CV_16UC1, data)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace p4d {

// PNG compression levels (zlib, lossless either way): 9 keeps the committed samples small; 1 writes per-frame outputs
// (segmentation masks) several times faster at a slightly larger size.
constexpr int kPngCompressionSmallest = 9;
constexpr int kPngCompressionFast = 1;

// 16-bit depth in sensor units (multiply by the camera's depth_scale_m for metres); 0 means no depth.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<uint16_t> data;  // row-major, width * height
  uint16_t at(int u, int v) const { return data[static_cast<size_t>(v) * width + u]; }
};

// 8-bit colour, interleaved R G B (not OpenCV's BGR).
struct ColorImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 * width * height
};

// 8-bit grey (luma), for detectors.
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> data;  // row-major, width * height
};

// Per-pixel integer labels (0 = background / no label), from 8- or 16-bit single-channel PNGs.
struct LabelImage {
  int width = 0;
  int height = 0;
  std::vector<uint16_t> data;
};

// Loaders. Each throws InputError naming the file for a missing, truncated or undecodable image, and for an
// image of the wrong kind ("expected 16-bit single-channel PNG, found 8-bit 3-channel").
DepthImage LoadDepthImage(const std::string& path);
ColorImage LoadColorImage(const std::string& path);  // 8-bit grey, RGB or RGBA (alpha dropped)
LabelImage LoadLabelImage(const std::string& path);  // 8- or 16-bit single channel
GreyImage LoadGreyImage(const std::string& path);    // any 8-bit image as luma (JPEG: the decoded Y channel)

// Writers (PNG, atomically via AtomicFile). Used by the sample generator and by tests.
void SaveDepthPng(const DepthImage& image, const std::string& path);
void SaveColorPng(const ColorImage& image, const std::string& path);
void SaveLabelPng(const LabelImage& image, const std::string& path, int compression = kPngCompressionSmallest);
// Baseline JPEG at `quality` in [1, 100] (OpenCV's libjpeg: the same bytes for the same input).
void SaveColorJpeg(const ColorImage& image, const std::string& path, int quality);

}  // namespace p4d
