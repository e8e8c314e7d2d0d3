// ChArUco targets: their target file, their drawing, and their detection back from a drawn board seen in
// perspective (whole, printed inverted, and partly outside the image).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "calib/detect.h"
#include "calib/target.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

const char* kCharucoYaml =
    "format_version: 1\ntype: charuco\nrows: 5\ncols: 4\nsquare_size_m: 0.03\nmarker_size_m: 0.0225\n"
    "dictionary: DICT_4X4_1000\nmargin_m: 0.01\n";
constexpr double kCharucoPixelsPerM = 4000;  // 120 px squares, 90 px markers, 40 px margin
constexpr int kCharucoImageWidth = 1000, kCharucoImageHeight = 800;
constexpr uint8_t kCharucoBackground = 128;

CalibrationTarget CharucoTarget(bool inverted) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "charuco.yaml", std::string(kCharucoYaml) + (inverted ? "inverted: true\n" : ""));
  return ReadTarget((dir / "charuco.yaml").string());
}

// A homography from the drawing onto a 1000 x 800 image: the board shrunk, rotated and in perspective.
cv::Matx33d CharucoView() {
  const std::vector<cv::Point2f> drawn = {{0, 0}, {560, 0}, {560, 680}, {0, 680}};
  const std::vector<cv::Point2f> seen = {{260, 90}, {690, 140}, {650, 700}, {230, 650}};
  return cv::Matx33d(cv::getPerspectiveTransform(drawn, seen));
}

// Supersampling of WarpDrawing: the drawing is warped onto an image this many times larger, then averaged down.
constexpr int kCharucoSupersampling = 4;

// The drawing seen through `view`, grey, the background mid-grey, anti-aliased (bilinear sampling alone biases the
// edges of a shrunk drawing by up to ~0.1 px).
GreyImage WarpDrawing(const ColorImage& drawing, const cv::Matx33d& view) {
  cv::Mat rgb(drawing.height, drawing.width, CV_8UC3, const_cast<uint8_t*>(drawing.rgb.data())), grey, fine, warped;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  // Pixel centres at integers: pixel k of the reduced image averages fine pixels s k .. s k + s - 1, centred at
  // s k + (s - 1) / 2.
  const double s = kCharucoSupersampling, centre = (s - 1) / 2;
  const cv::Matx33d to_fine(s, 0, centre, 0, s, centre, 0, 0, 1);
  cv::warpPerspective(grey, fine, to_fine * view,
                      cv::Size(kCharucoSupersampling * kCharucoImageWidth, kCharucoSupersampling * kCharucoImageHeight),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, kCharucoBackground);
  cv::resize(fine, warped, cv::Size(kCharucoImageWidth, kCharucoImageHeight), 0, 0, cv::INTER_AREA);
  GreyImage image;
  image.width = warped.cols;
  image.height = warped.rows;
  image.data.assign(warped.data, warped.data + warped.total());
  return image;
}

// Where board point `id` lies in the warped image: its drawn pixel (pixel centres at integers: a square edge at
// pixel k's left edge is at k - 0.5) through `view`.
Eigen::Vector2d ExpectedPixel(const CalibrationTarget& target, int id, const cv::Matx33d& view) {
  const Eigen::Vector3d point = target.Points()[id];
  const double margin_px = target.margin_m * kCharucoPixelsPerM;
  const cv::Vec3d drawn(margin_px + point.x() * kCharucoPixelsPerM - 0.5,
                        margin_px + point.y() * kCharucoPixelsPerM - 0.5, 1);
  const cv::Vec3d seen = view * drawn;
  return Eigen::Vector2d(seen[0] / seen[2], seen[1] / seen[2]);
}

// The largest distance of the detected corners from where they are, pixels; every id on the board, once.
double MaxCornerErrorPx(const CalibrationTarget& target, const TargetObservation& observation,
                        const cv::Matx33d& view) {
  double max_error_px = 0;
  std::vector<int> ids = observation.point_ids;
  std::sort(ids.begin(), ids.end());
  EXPECT_TRUE(std::adjacent_find(ids.begin(), ids.end()) == ids.end());
  for (size_t i = 0; i < observation.point_ids.size(); ++i) {
    const int id = observation.point_ids[i];
    EXPECT_TRUE(id >= 0 && id < static_cast<int>(target.Points().size()));
    max_error_px = std::max(max_error_px, (observation.pixels[i] - ExpectedPixel(target, id, view)).norm());
  }
  return max_error_px;
}

TEST(Target, ReadsCharucoAndPlacesItsInnerCorners) {
  const CalibrationTarget target = CharucoTarget(false);
  EXPECT_EQ(target.type, CalibrationTarget::Type::kCharuco);
  EXPECT_EQ(target.num_markers(), 10);
  EXPECT_FALSE(target.inverted);
  EXPECT_FALSE(target.legacy_pattern);
  const std::vector<Eigen::Vector3d> points = target.Points();
  ASSERT_EQ(points.size(), 12u);  // 4 x 3 inner corners of 5 x 4 squares
  EXPECT_TRUE(points[0].isApprox(Eigen::Vector3d(0.03, 0.03, 0)));
  EXPECT_TRUE(points[4].isApprox(Eigen::Vector3d(0.06, 0.06, 0)));  // row 1, column 1
  EXPECT_TRUE(target.DrawnSize().isApprox(Eigen::Vector2d(0.14, 0.17)));
  const ColorImage drawing = DrawTarget(target, kCharucoPixelsPerM);
  EXPECT_EQ(drawing.width, 560);
  EXPECT_EQ(drawing.height, 680);
  EXPECT_EQ(drawing.rgb[0], 255);  // white margin
  const size_t first_square = 3 * (static_cast<size_t>(60) * drawing.width + 60);
  EXPECT_EQ(drawing.rgb[first_square], 0);  // the top-left square is black (OpenCV >= 4.6)
  const ColorImage inverted = DrawTarget(CharucoTarget(true), kCharucoPixelsPerM);
  EXPECT_EQ(inverted.rgb[0], 0);
  EXPECT_EQ(inverted.rgb[first_square], 255);
}

TEST(Target, BadCharucoFilesNameTheField) {
  const auto dir = testing::TempDir();
  const std::string base = "format_version: 1\ntype: charuco\nrows: 5\ncols: 4\nsquare_size_m: 0.03\n";
  auto read = [&](const std::string& text) {
    testing::WriteText(dir / "bad.yaml", text);
    return ReadTarget((dir / "bad.yaml").string());
  };
  EXPECT_INPUT_ERROR(read(base + "marker_size_m: 0.02\ndictionary: DICT_4X4_1001\n"),
                     "dictionary: expected one of DICT_4X4_50");
  EXPECT_INPUT_ERROR(read(base + "marker_size_m: 0.03\ndictionary: DICT_4X4_50\n"),
                     "marker_size_m: expected less than square_size_m");
  EXPECT_INPUT_ERROR(read(base + "dictionary: DICT_4X4_50\n"), "marker_size_m");
  EXPECT_INPUT_ERROR(read(base + "marker_size_m: 22\ndictionary: DICT_4X4_50\n"), "millimetres by mistake");
  EXPECT_INPUT_ERROR(read("format_version: 1\ntype: charuco\nrows: 12\ncols: 12\nsquare_size_m: 0.03\n"
                          "marker_size_m: 0.02\ndictionary: DICT_4X4_50\n"),
                     "dictionary: expected one with at least the board's 72 markers");
  EXPECT_INPUT_ERROR(read("format_version: 1\ntype: charuco\nrows: 6\ncols: 4\nsquare_size_m: 0.03\n"
                          "marker_size_m: 0.02\ndictionary: DICT_4X4_50\nlegacy_pattern: true\n"),
                     "legacy_pattern: expected false, or an odd number of rows");
  EXPECT_INPUT_ERROR(read(base + "marker_size_m: 0.02\ndictionary: DICT_4X4_50\ninverted: maybe\n"), "inverted");
  EXPECT_INPUT_ERROR(read(base + "marker_size_m: 0.02\ndictionary: DICT_4X4_50\ntag_size_m: 0.02\n"),
                     "tag_size_m: expected a field of a charuco target");
  EXPECT_INPUT_ERROR(read("format_version: 1\ntype: charuco\nrows: 1\ncols: 4\nsquare_size_m: 0.03\n"
                          "marker_size_m: 0.02\ndictionary: DICT_4X4_50\n"),
                     "rows: expected an integer in [2, 100]");
  // Legacy layout of an odd-row board is the same as OpenCV >= 4.6's.
  EXPECT_TRUE(read(base + "marker_size_m: 0.02\ndictionary: DICT_4X4_50\nlegacy_pattern: true\n").legacy_pattern);
}

// Sub-pixel accuracy asked of the detected corners of a rendered board, pixels.
constexpr double kCharucoMaxErrorPx = 0.15;

TEST(DetectTarget, FindsEveryCharucoCornerWithItsIdToSubPixel) {
  const CalibrationTarget target = CharucoTarget(false);
  const cv::Matx33d view = CharucoView();
  const GreyImage image = WarpDrawing(DrawTarget(target, kCharucoPixelsPerM), view);
  const TargetObservation observation = DetectTarget(target, image, {}, nullptr);
  EXPECT_EQ(observation.tags_accepted, 10);
  ASSERT_EQ(observation.point_ids.size(), 12u);
  EXPECT_LT(MaxCornerErrorPx(target, observation, view), kCharucoMaxErrorPx);
}

TEST(DetectTarget, FindsAnInvertedCharucoPrintWhenDeclaredInverted) {
  const CalibrationTarget inverted = CharucoTarget(true);
  const cv::Matx33d view = CharucoView();
  const GreyImage image = WarpDrawing(DrawTarget(inverted, kCharucoPixelsPerM), view);
  const TargetObservation observation = DetectTarget(inverted, image, {}, nullptr);
  ASSERT_EQ(observation.point_ids.size(), 12u);
  EXPECT_LT(MaxCornerErrorPx(inverted, observation, view), kCharucoMaxErrorPx);
}

TEST(DetectTarget, CountsTheCornersOfAPartialCharucoView) {
  const CalibrationTarget target = CharucoTarget(false);
  // The view shifted left so that the board's left part falls outside the image.
  const cv::Matx33d view = cv::Matx33d(1, 0, -330, 0, 1, 0, 0, 0, 1) * CharucoView();
  const GreyImage image = WarpDrawing(DrawTarget(target, kCharucoPixelsPerM), view);
  const TargetObservation observation = DetectTarget(target, image, {}, nullptr);
  EXPECT_GE(observation.point_ids.size(), 3u);
  EXPECT_LT(observation.point_ids.size(), 12u);
  EXPECT_LT(MaxCornerErrorPx(target, observation, view), kCharucoMaxErrorPx);
  for (const Eigen::Vector2d& pixel : observation.pixels) EXPECT_GE(pixel.x(), 0);
}

}  // namespace
}  // namespace p4d
