// OpenCV's ChArUco board of a target (type: charuco), shared by the drawing (target.cc) and the detection
// (detect.cc). Internal to p4d_calib: it needs OpenCV's headers, which the library's users do not see.
#pragma once

#include <opencv2/aruco/charuco.hpp>

#include "calib/target.h"

namespace p4d {

// The board of a ChArUco target (its dictionary known: ReadTarget checked it).
cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationTarget& target);

}  // namespace p4d
