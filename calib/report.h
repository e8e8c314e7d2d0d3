// A picture of a camera's calibration residuals that a person can read (`p4d calibrate --report`).
#pragma once

#include "calib/calibrate.h"
#include "geometry/image.h"

namespace p4d {

// Draws every view's observations of `camera` over `background` (one of its images): detected corners as green
// circles, reprojected corners as red dots, the residual vectors magnified `magnification` times as yellow lines,
// outliers in magenta, and a legend with the RMS error and the magnification.
ColorImage DrawResiduals(const GreyImage& background, const CameraCalibration& camera, double magnification);

}  // namespace p4d
