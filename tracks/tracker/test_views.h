// Hand-made views for the tracker's unit tests: one pinhole camera at the world origin (OpenCV axes) looking at
// surfaces given as depth functions.
#pragma once

#include <functional>

#include "geometry/camera.h"
#include "geometry/test_camera.h"
#include "tracks/tracker/view.h"

namespace p4d::tracker::testing {

inline CameraIntrinsics TestIntrinsics() { return ::p4d::testing::CentredPinhole(64, 48, 100); }

// A view whose depth at pixel (u, v) is depth_m(x, y) on the pixel centre's ray (x, y: the ray's unit-z
// coordinates), quantised to 0.1 mm; 0 where depth_m returns <= 0. Mask all `mask_value` (none when < 0).
inline View MakeView(const CameraIntrinsics& k, const std::function<double(double, double)>& depth_m,
                     int mask_value = -1) {
  View view;
  view.depth_scale_m = 1e-4;
  view.depth.width = k.width;
  view.depth.height = k.height;
  view.depth.data.assign(static_cast<size_t>(k.width) * k.height, 0);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const double z = depth_m((u - k.cx) / k.fx, (v - k.cy) / k.fy);
      if (z > 0) view.depth.data[static_cast<size_t>(v) * k.width + u] = static_cast<uint16_t>(std::lround(z / 1e-4));
    }
  }
  if (mask_value >= 0) {
    view.mask.width = k.width;
    view.mask.height = k.height;
    view.mask.data.assign(view.depth.data.size(), static_cast<uint16_t>(mask_value));
  }
  view.grey = cv::Mat(k.height, k.width, CV_8UC1, cv::Scalar(128));
  return view;
}

}  // namespace p4d::tracker::testing
