#include "calib/video_sync.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "core/text_lines.h"

namespace p4d {

void VideoSyncOptions::Check() const { CheckFields(*this, "VideoSyncOptions"); }

namespace {

constexpr const char* kCaliscopeHeader = "sync_index,cam_id,frame_time";
constexpr size_t kCaliscopeColumns = 3;
constexpr const char* kFrameTimesHeader = "frame,time_s";
constexpr size_t kFrameTimesColumns = 2;

// `line` without blanks (spaces, tabs, carriage returns): a header as written.
std::string Compact(const std::string& line) {
  std::string compact;
  for (char c : line) {
    if (c != ' ' && c != '\t' && c != '\r') compact += c;
  }
  return compact;
}

// The trailing digits of `text` as a number; -1 when it does not end in digits (or they do not fit an int).
int TrailingNumber(const std::string& text) {
  const size_t start = text.find_last_not_of("0123456789") + 1;  // npos + 1 == 0: all digits
  constexpr size_t kMaxDigits = 9;
  if (start >= text.size() || text.size() - start > kMaxDigits) return -1;
  return std::stoi(text.substr(start));
}

}  // namespace

std::map<int, std::vector<double>> ReadCaliscopeTimestamps(const std::string& path) {
  std::map<int, std::vector<double>> times;
  bool header = false;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = path + ": line " + std::to_string(line_number);
    if (!header) {
      if (Compact(line) != kCaliscopeHeader) {
        throw InputError(where, "header", kCaliscopeHeader, "'" + Trim(line) + "'");
      }
      header = true;
      return;
    }
    const std::vector<double> row = ParseNumbers(path, line_number, line);
    if (row.size() != kCaliscopeColumns) {
      throw InputError(where, "row", "sync_index, cam_id, frame_time", std::to_string(row.size()) + " numbers");
    }
    const double cam_id = row[1], time_s = row[2];
    if (!(cam_id >= 0 && cam_id == std::floor(cam_id) && cam_id < std::numeric_limits<int>::max())) {
      throw InputError(where, "cam_id", "an integer >= 0", Trim(line));
    }
    if (!std::isfinite(time_s)) throw InputError(where, "frame_time", "seconds", Trim(line));
    times[static_cast<int>(cam_id)].push_back(time_s);
  });
  if (times.empty()) throw InputError(path, "rows", "at least one frame (sync_index, cam_id, frame_time)", "none");
  for (auto& [cam_id, camera_times] : times) std::sort(camera_times.begin(), camera_times.end());
  return times;
}

std::vector<double> ReadFrameTimes(const std::string& path) {
  std::vector<double> times;
  bool header = false;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = path + ": line " + std::to_string(line_number);
    if (!header) {
      if (Compact(line) != kFrameTimesHeader) {
        throw InputError(where, "header", kFrameTimesHeader, "'" + Trim(line) + "'");
      }
      header = true;
      return;
    }
    const std::vector<double> row = ParseNumbers(path, line_number, line);
    if (row.size() != kFrameTimesColumns) {
      throw InputError(where, "row", "frame, time_s", std::to_string(row.size()) + " numbers");
    }
    if (row[0] != static_cast<double>(times.size())) {
      throw InputError(where, "frame", std::to_string(times.size()) + " (one row per frame of the video, in order)",
                       Trim(line));
    }
    if (!std::isfinite(row[1])) throw InputError(where, "time_s", "seconds", Trim(line));
    times.push_back(row[1]);
  });
  if (times.empty()) throw InputError(path, "rows", "at least one frame (frame, time_s)", "none");
  return times;
}

std::vector<std::vector<int64_t>> PairFramesByTime(const std::vector<std::vector<double>>& frame_times,
                                                   const VideoSyncOptions& options) {
  options.Check();
  struct TimedFrame {
    double time_s;
    size_t camera, index;
  };
  std::vector<TimedFrame> frames;
  std::vector<std::vector<int64_t>> numbers(frame_times.size());
  for (size_t c = 0; c < frame_times.size(); ++c) {
    if (!std::is_sorted(frame_times[c].begin(), frame_times[c].end())) {
      throw InputError("frame times of camera " + std::to_string(c) + ": not ascending");
    }
    numbers[c].assign(frame_times[c].size(), -1);
    for (size_t i = 0; i < frame_times[c].size(); ++i) frames.push_back({frame_times[c][i], c, i});
  }
  std::stable_sort(frames.begin(), frames.end(),
                   [](const TimedFrame& a, const TimedFrame& b) { return a.time_s < b.time_s; });
  int64_t group = -1;
  double group_start_s = 0;
  std::vector<bool> in_group(frame_times.size(), false);
  for (const TimedFrame& frame : frames) {
    if (group < 0 || frame.time_s - group_start_s > options.sync_tolerance_s || in_group[frame.camera]) {
      ++group;
      group_start_s = frame.time_s;
      std::fill(in_group.begin(), in_group.end(), false);
    }
    in_group[frame.camera] = true;
    numbers[frame.camera][frame.index] = group % options.frame_step == 0 ? group : -1;
  }
  return numbers;
}

int CaliscopeCameraId(const std::string& name, const std::string& video) {
  const int from_video = TrailingNumber(std::filesystem::path(video).stem().string());
  return from_video >= 0 ? from_video : TrailingNumber(name);
}

}  // namespace p4d
