// Pictures of a calibration that a person can read without the JSON (`p4d calibrate --report`): per view its own
// corners on its own image, an error histogram and a corner coverage map per camera, and a one-page summary.
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.h"
#include "geometry/image.h"

namespace p4d {

// One view's observations over that view's image: detected corners as green rings, reprojected corners as red dots
// drawn on top, the error vectors magnified `magnification` times as yellow lines (outliers magenta), and a legend
// naming the camera, frame, RMS and the magnification.
ColorImage DrawViewResiduals(const GreyImage& image, const CameraCalibration& camera, const ViewResidual& view,
                             double magnification);

// The views drawn per camera: the worst (largest RMS) first, then evenly spaced ones, `count` in all.
std::vector<int> ReportViews(const CameraCalibration& camera, int count);

// A histogram of the inlier reprojection errors (pixels), with the median, RMS and 95th percentile marked.
ColorImage DrawErrorHistogram(const CameraCalibration& camera);

// Where the camera saw target corners: the image split into kCoverageColumns x kCoverageRows cells, a cell covered
// when an inlier corner was detected in it (any view); drawn over `background`, with every corner as a dot.
struct Coverage {
  ColorImage image;
  double fraction = 0;  // covered cells / all cells
};
constexpr int kCoverageColumns = 16;
constexpr int kCoverageRows = 12;
Coverage DrawCoverage(const GreyImage& background, const CameraCalibration& camera);

// One camera's row of the summary page.
struct SummaryRow {
  std::vector<std::string> lines;  // text: RMS, views, coverage, pose relative to the world camera
  ColorImage coverage, worst_view, histogram;
};

// The one-page summary: a title line, then per camera its text and three pictures side by side.
ColorImage DrawSummaryPage(const std::string& title, const std::vector<SummaryRow>& rows);

}  // namespace p4d
