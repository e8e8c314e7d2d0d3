#include "calib/report.h"

#include <gtest/gtest.h>

namespace p4d {
namespace {

// A camera whose views put corners in the left half of a 160 x 120 image only; view 2 has the largest error.
CameraCalibration HalfCoveredCamera() {
  CameraCalibration camera;
  camera.name = "cam";
  for (int v = 0; v < 5; ++v) {
    ViewResidual view;
    view.frame = 10 * v;
    for (int y = 2; y < 120; y += 5) {
      for (int x = 2; x < 80; x += 5) {
        view.detected_px.emplace_back(x, y);
        view.reprojected_px.emplace_back(x + (v == 2 ? 0.5 : 0.1), y);
        view.inlier.push_back(true);
      }
    }
    view.rms_px = v == 2 ? 0.5 : 0.1;
    camera.views.push_back(view);
  }
  camera.rms_px = 0.2;
  return camera;
}

TEST(CalibrationReport, CoverageCountsTheCellsWithCorners) {
  const CameraCalibration camera = HalfCoveredCamera();
  GreyImage background;
  background.width = 160;
  background.height = 120;
  background.data.assign(160 * 120, 128);
  const Coverage coverage = DrawCoverage(background, camera);
  EXPECT_DOUBLE_EQ(coverage.fraction, 0.5);  // the left 8 of 16 columns, every row
  EXPECT_EQ(coverage.image.width, 160);
}

TEST(CalibrationReport, ViewsWorstFirstThenEvenlySpaced) {
  const CameraCalibration camera = HalfCoveredCamera();
  EXPECT_EQ(ReportViews(camera, 3), (std::vector<int>{2, 0, 4}));
  EXPECT_EQ(ReportViews(camera, 1), (std::vector<int>{2}));
  EXPECT_EQ(ReportViews(camera, 9).size(), 5u);  // at most every view
  EXPECT_TRUE(ReportViews(camera, 0).empty());
}

TEST(CalibrationReport, HistogramAndSummaryPageHaveTheirSizes) {
  const CameraCalibration camera = HalfCoveredCamera();
  const ColorImage histogram = DrawErrorHistogram(camera);
  EXPECT_GT(histogram.width, 0);
  SummaryRow row;
  row.lines = {"cam", "RMS 0.2 px"};
  row.histogram = histogram;
  const ColorImage page = DrawSummaryPage("title", {row, row});
  EXPECT_GT(page.height, 2 * histogram.height);  // a title band and two rows
}

}  // namespace
}  // namespace p4d
