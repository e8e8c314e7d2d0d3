// Helpers for the unit tests (not part of any library): a distortion-free pinhole camera whose principal point is
// the image centre (OpenCV's pixel-centre convention).
#pragma once

#include "geometry/camera.h"

namespace p4d::testing {

inline CameraIntrinsics CentredPinhole(int width, int height, double focal_px) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = focal_px;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return k;
}

}  // namespace p4d::testing
