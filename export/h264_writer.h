// Internal to export/: an H.264 MP4 writer on FFmpeg's libavformat and libavcodec (libx264) with a chosen x264
// preset. OpenCV's VideoWriter cannot set one, and x264's default ("medium") cost 11 ms per 640 x 480 overlay frame,
// a third of `p4d annotate`. One encoder thread, so that reruns write the same bytes and batch workers do not
// compete; FFmpeg's log is silenced (library code never prints).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace p4d {

class H264Writer {
 public:
  // Opens `path` (MP4) for frames of width x height pixels (odd sizes are padded by a pixel) at `fps`, encoded
  // with x264's `preset` (its name) at constant rate factor `crf` (0-51, lower is better). Throws
  // InputError naming the path where the file cannot be opened or FFmpeg has no libx264 encoder.
  H264Writer(const std::string& path, double fps, int width, int height, const std::string& preset, int crf);
  ~H264Writer();  // without Finish(): closed, incomplete
  H264Writer(const H264Writer&) = delete;
  H264Writer& operator=(const H264Writer&) = delete;

  // One frame, 8-bit BGR rows of `step` bytes. Throws InputError naming the path when writing fails.
  void Write(const uint8_t* bgr, size_t step);
  // Flushes the encoder and writes the file's index. Throws InputError naming the path when that fails.
  void Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Whether FFmpeg has a libx264 encoder.
bool H264Available();

}  // namespace p4d
