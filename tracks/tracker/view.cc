#include "tracks/tracker/view.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace p4d::tracker {

View LoadView(const Episode& episode, int camera, int frame_index) {
  RgbdFrame frame = LoadFrame(episode, camera, frame_index);
  if (std::none_of(frame.depth.data.begin(), frame.depth.data.end(), [](uint16_t d) { return d != 0; })) {
    throw InputError(FrameDepthName(episode, camera, frame_index), "depth", "some valid (non-zero) depth", "all zero");
  }
  View view;
  cv::Mat rgb(frame.color.height, frame.color.width, CV_8UC3, frame.color.rgb.data());
  cv::cvtColor(rgb, view.grey, cv::COLOR_RGB2GRAY);
  view.depth = std::move(frame.depth);
  view.mask = std::move(frame.mask);
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  view.world_from_camera = rig_camera.WorldFromCamera(episode.frames[frame_index]);
  view.camera_from_world = view.world_from_camera.inverse();
  view.depth_scale_m = rig_camera.depth_scale_m;
  return view;
}

double DepthNear(const View& view, int u, int v, double expected_m, double edge_jump_rel, bool* on_edge) {
  constexpr double kNoDepthYet = 1e9;  // metres, above any depth
  double best = 0, low = kNoDepthYet, high = 0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int x = std::clamp(u + du, 0, view.depth.width - 1), y = std::clamp(v + dv, 0, view.depth.height - 1);
      const double z = view.depth_m(x, y);
      if (z <= 0) continue;
      low = std::min(low, z);
      high = std::max(high, z);
      const double target = expected_m > 0 ? expected_m : view.depth_m(u, v);
      if (best == 0 || std::abs(z - target) < std::abs(best - target)) best = z;
    }
  }
  if (on_edge != nullptr) *on_edge = high > 0 && high - low > edge_jump_rel * low;
  return best;
}

int MaskAt(const View& view, double x, double y) {
  if (view.mask.data.empty()) return -1;
  const int u = static_cast<int>(std::lround(x)), v = static_cast<int>(std::lround(y));
  if (u < 0 || v < 0 || u >= view.mask.width || v >= view.mask.height) return -1;
  return view.mask.data[static_cast<size_t>(v) * view.mask.width + u];
}

bool LiftPixel(const RegistrationView& r, int u, int v, Vec3* world) {
  const double z = r.view->depth_m(u, v);
  const float x = r.rays->x(u, v), y = r.rays->y(u, v);
  if (z <= 0 || !std::isfinite(x)) return false;
  *world = r.view->world_from_camera * Vec3(x * z, y * z, z);
  return true;
}

}  // namespace p4d::tracker
