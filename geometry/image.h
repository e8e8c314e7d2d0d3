// Plain image containers and their loading with validation. OpenCV stays in the .cc file: these are simple
// row-major buffers that any later stage can wrap without copying (cv::Mat(height, width, CV_16UC1, data)).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"

namespace p4d {

// PNG compression levels (zlib's; lossless at every level: the decoded pixels are the same, only the size and the
// time to write differ). 1 is what P4D writes by default (a 640x480 RGB frame in ~15 ms against ~410 ms at 9, for
// files ~15 % larger); 9 keeps the committed samples small (samples/regenerate.sh passes --png-compression 9).
constexpr int kPngCompressionStored = 0;
constexpr int kPngCompressionFast = 1;
constexpr int kPngCompressionSmallest = 9;
constexpr int kPngCompressionDefault = kPngCompressionFast;

// How P4D writes PNGs: the one field every command that writes frames or masks takes (import rosbag, simulate
// render, synth, target), flattened into its options (`--png-compression`, JSON key `png_compression`).
struct PngOptions {
  int png_compression = kPngCompressionDefault;  // zlib level of written PNGs, [0, 9] (0 = stored, 9 = smallest)

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"png_compression", &png_compression,
                     "zlib level of the PNGs written, [0, 9]: 1 (default) writes fastest, 9 smallest (~14 % smaller, "
                     "~20x slower), 0 stores; the decoded pixels are the same at every level",
                     Between(kPngCompressionStored, kPngCompressionSmallest)});
  }
  // Throws InputError "PngOptions.png_compression = <value> (must be in [0, 9])".
  void Check() const;
};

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

// JPEG files decoded with corrupt data that libjpeg repaired (its warnings, e.g. "Corrupt JPEG data: premature end
// of data segment": the rest of the scan is filled in grey), process-wide and thread-safe. Such frames are decoded
// as libjpeg repairs them, not refused; nothing is printed: the CLI writes the count into its summaries
// (docs/formats.md). A JPEG libjpeg cannot decode at all is an InputError.
struct CorruptJpegFrames {
  int64_t files = 0;   // distinct files
  std::string first;   // "PATH: libjpeg's first warning" of the first such file; empty when none
};
CorruptJpegFrames CorruptJpegFramesDecoded();

// Writers (PNG at zlib level `compression` in [0, 9], atomically via AtomicFile; the same bytes for the same image
// and level).
void SaveDepthPng(const DepthImage& image, const std::string& path, int compression = kPngCompressionDefault);
void SaveColorPng(const ColorImage& image, const std::string& path, int compression = kPngCompressionDefault);
void SaveLabelPng(const LabelImage& image, const std::string& path, int compression = kPngCompressionDefault);
// Baseline JPEG at `quality` in [1, 100] (OpenCV's libjpeg: the same bytes for the same input).
void SaveColorJpeg(const ColorImage& image, const std::string& path, int quality);

}  // namespace p4d
