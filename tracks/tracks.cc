#include "tracks/tracks.h"

#include <cmath>

#include "core/error.h"

namespace p4d {
namespace {

void RequireSize(const std::string& where, const char* dataset, size_t actual, size_t expected,
                 const std::string& shape) {
  if (actual != expected) {
    throw InputError(where, dataset, std::to_string(expected) + " values (" + shape + ")", std::to_string(actual));
  }
}

}  // namespace

const char* PointLabelName(PointLabel label) {
  switch (label) {
    case PointLabel::kUnknown: return "unknown";
    case PointLabel::kBackground: return "background";
    case PointLabel::kRobot: return "robot";
    case PointLabel::kObject: return "object";
  }
  return "invalid";
}

Tracks Tracks::Zeros(int num_frames, int num_points) {
  Tracks tracks;
  tracks.num_frames = num_frames;
  tracks.num_points = num_points;
  const size_t tn = static_cast<size_t>(num_frames) * num_points;
  tracks.points.assign(3 * tn, 0.0f);
  tracks.visible.assign(tn, 0);
  tracks.query_frame.assign(num_points, 0);
  tracks.label.assign(num_points, static_cast<uint8_t>(PointLabel::kUnknown));
  return tracks;
}

void Tracks::Check(const std::string& where) const {
  if (num_frames <= 0) throw InputError(where, "points", "at least one frame (T > 0)", "T = " + std::to_string(num_frames));
  if (num_points < 0) throw InputError(where, "points", "N >= 0", "N = " + std::to_string(num_points));
  const size_t tn = static_cast<size_t>(num_frames) * num_points;
  const std::string t_n = "T=" + std::to_string(num_frames) + ", N=" + std::to_string(num_points);
  RequireSize(where, "points", points.size(), 3 * tn, "[T, N, 3] with " + t_n);
  RequireSize(where, "visible", visible.size(), tn, "[T, N] with " + t_n);
  RequireSize(where, "query_frame", query_frame.size(), num_points, "[N]");
  RequireSize(where, "label", label.size(), num_points, "[N]");
  if (!visible_per_camera.empty() || !camera_names.empty()) {
    RequireSize(where, "visible_per_camera", visible_per_camera.size(), camera_names.size() * tn,
                "[C, T, N] with C=" + std::to_string(camera_names.size()) + ", " + t_n);
  }
  if (!frame_numbers.empty()) RequireSize(where, "frame_numbers", frame_numbers.size(), num_frames, "[T]");
  for (size_t t = 1; t < frame_numbers.size(); ++t) {
    if (frame_numbers[t] <= frame_numbers[t - 1]) {
      throw InputError(where, "frame_numbers", "increasing frame numbers",
                       frame_numbers[t] == frame_numbers[t - 1] ? std::to_string(frame_numbers[t]) + " twice"
                                                                : std::to_string(frame_numbers[t]) + " after " +
                                                                      std::to_string(frame_numbers[t - 1]));
    }
  }
  if (!timestamps_s.empty()) RequireSize(where, "timestamps_s", timestamps_s.size(), num_frames, "[T]");
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i])) {
      const size_t t = i / 3 / num_points, n = i / 3 % num_points;
      throw InputError(where, "points", "finite coordinates",
                       std::string(std::isnan(points[i]) ? "NaN" : "Inf") + " at frame " + std::to_string(t) +
                           ", point " + std::to_string(n));
    }
  }
  for (const std::vector<uint8_t>* flags : {&visible, &visible_per_camera}) {
    for (uint8_t value : *flags) {
      if (value > 1) {
        throw InputError(where, flags == &visible ? "visible" : "visible_per_camera", "0 or 1",
                         std::to_string(value));
      }
    }
  }
  for (int n = 0; n < num_points; ++n) {
    if (query_frame[n] < 0 || query_frame[n] >= num_frames) {
      throw InputError(where, "query_frame", "frame indices in [0, " + std::to_string(num_frames) + ")",
                       std::to_string(query_frame[n]) + " for point " + std::to_string(n));
    }
    if (label[n] > static_cast<uint8_t>(PointLabel::kObject)) {
      throw InputError(where, "label", "codes 0..3 (unknown, background, robot, object)",
                       std::to_string(label[n]) + " for point " + std::to_string(n));
    }
  }
}

Tracks SelectPoints(const Tracks& tracks, const std::vector<int>& indices) {
  const int T = tracks.num_frames, N = tracks.num_points, M = static_cast<int>(indices.size());
  Tracks out = Tracks::Zeros(T, M);
  out.camera_names = tracks.camera_names;
  out.frame_numbers = tracks.frame_numbers;
  out.timestamps_s = tracks.timestamps_s;
  out.metadata = tracks.metadata;
  const size_t C = tracks.camera_names.size();
  if (!tracks.visible_per_camera.empty()) out.visible_per_camera.resize(C * T * M);
  for (int i = 0; i < M; ++i) {
    const int n = indices[i];
    P4D_CHECK(n >= 0 && n < N, "point index out of range");
    out.query_frame[i] = tracks.query_frame[n];
    out.label[i] = tracks.label[n];
    for (int t = 0; t < T; ++t) {
      out.point(t, i) = tracks.point(t, n);
      out.visible[static_cast<size_t>(t) * M + i] = tracks.visible[static_cast<size_t>(t) * N + n];
      for (size_t c = 0; c < C && !tracks.visible_per_camera.empty(); ++c) {
        out.visible_in(c, t, i) = tracks.visible_in(c, t, n);
      }
    }
  }
  return out;
}

}  // namespace p4d
