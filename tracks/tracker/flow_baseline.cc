#include "tracks/tracker/flow_baseline.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "geometry/image.h"

namespace p4d {
namespace {

struct View {
  cv::Mat grey;
  DepthImage depth;
};

View Load(const Episode& episode, int camera, int t) {
  View view;
  GreyImage grey = LoadFrameGrey(episode, camera, t);
  view.grey = cv::Mat(grey.height, grey.width, CV_8UC1, grey.data.data()).clone();
  view.depth = LoadFrameDepth(episode, camera, t);
  return view;
}

}  // namespace

Tracks RunFlowChainingBaseline(const Episode& episode, const Tracks& queries, Progress* progress) {
  const int T = episode.num_frames(), N = queries.num_points, C = episode.num_cameras();
  if (queries.num_frames != T) {
    throw InputError("queries", "frames", std::to_string(T) + " frames (as the episode)",
                     std::to_string(queries.num_frames));
  }
  Tracks out = queries;
  out.camera_names.clear();
  out.visible_per_camera.clear();
  std::fill(out.visible.begin(), out.visible.end(), 0);
  for (int t = 0; t < T; ++t) {
    for (int n = 0; n < N; ++n) out.point(t, n) = queries.point(queries.query_frame[n], n);
  }

  // The camera of each point and its pixel at the query frame.
  std::vector<int> camera_of(N, -1);
  std::vector<cv::Point2f> query_pixel(N);
  for (int n = 0; n < N; ++n) {
    const int t = queries.query_frame[n];
    for (int c = 0; c < C && camera_of[n] < 0; ++c) {
      const RigCamera& camera = episode.rig.cameras[c];
      int in_queries = -1;
      for (size_t k = 0; k < queries.camera_names.size(); ++k) {
        if (queries.camera_names[k] == camera.name) in_queries = static_cast<int>(k);
      }
      const Eigen::Vector3d p = camera.WorldFromCamera(episode.frames[t]).inverse() * queries.point(t, n).cast<double>();
      if (p.z() <= 1e-6) continue;
      const Eigen::Vector2d pixel = camera.intrinsics.Project(p);
      const bool inside = pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() <= camera.intrinsics.width - 1 &&
                          pixel.y() <= camera.intrinsics.height - 1;
      const bool seen = in_queries >= 0 ? queries.is_visible_in(in_queries, t, n) : inside;
      if (inside && seen) {
        camera_of[n] = c;
        query_pixel[n] = cv::Point2f(static_cast<float>(pixel.x()), static_cast<float>(pixel.y()));
      }
    }
  }

  ProgressStart(progress, "flow baseline", static_cast<int64_t>(C) * 2 * T);
  for (int c = 0; c < C; ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    std::vector<int> points;
    for (int n = 0; n < N; ++n) {
      if (camera_of[n] == c) points.push_back(n);
    }
    // Lifts point n's pixel at frame t; false without depth.
    auto lift = [&](int n, int t, const View& view, const cv::Point2f& pixel) {
      const int u = static_cast<int>(std::lround(pixel.x)), v = static_cast<int>(std::lround(pixel.y));
      if (u < 0 || v < 0 || u >= view.depth.width || v >= view.depth.height || view.depth.at(u, v) == 0) return false;
      Eigen::Vector3d ray;
      if (!camera.intrinsics.PixelToRay(Eigen::Vector2d(pixel.x, pixel.y), &ray)) return false;
      const Eigen::Vector3d world = camera.WorldFromCamera(episode.frames[t]) * (ray * view.depth.at(u, v) * camera.depth_scale_m);
      out.point(t, n) = world.cast<float>();
      out.visible[static_cast<size_t>(t) * N + n] = 1;
      return true;
    };
    for (const int direction : {+1, -1}) {
      std::vector<cv::Point2f> pixel(N);
      std::vector<bool> alive(N, false);
      const int first = direction > 0 ? 0 : T - 1;
      View previous = Load(episode, c, first);
      for (int step = 0; step < T; ++step) {
        const int t = direction > 0 ? step : T - 1 - step;
        View current = step == 0 ? previous : Load(episode, c, t);
        std::vector<int> moving;
        std::vector<cv::Point2f> from, to;
        for (int n : points) {
          if (alive[n]) {
            moving.push_back(n);
            from.push_back(pixel[n]);
          }
        }
        if (!from.empty()) {
          std::vector<uint8_t> status;
          std::vector<float> error;
          cv::calcOpticalFlowPyrLK(previous.grey, current.grey, from, to, status, error, cv::Size(21, 21), 3);
          for (size_t i = 0; i < moving.size(); ++i) {
            const int n = moving[i];
            if (status[i] && lift(n, t, current, to[i])) {
              pixel[n] = to[i];
            } else {
              alive[n] = false;
              for (int s = t; s >= 0 && s < T; s += direction) out.point(s, n) = out.point(t - direction, n);
            }
          }
        }
        // Points start at their query frame (forward pass) or at the frame before it (backward pass).
        for (int n : points) {
          const int q = queries.query_frame[n];
          if (direction > 0 && t == q) {
            pixel[n] = query_pixel[n];
            alive[n] = lift(n, t, current, pixel[n]);
            if (!alive[n]) out.point(t, n) = queries.point(q, n);
          } else if (direction < 0 && t == q) {
            pixel[n] = query_pixel[n];
            alive[n] = true;  // the backward pass flows from the query pixel to frame q - 1
          }
        }
        previous = std::move(current);
        ProgressAdvance(progress);
      }
    }
  }
  ProgressFinish(progress);
  return out;
}

}  // namespace p4d
