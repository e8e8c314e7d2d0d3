#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "calib/detect.h"
#include "calib/target.h"
#include "core/error.h"
#include "core/test_util.h"
#include "geometry/image.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;

const fs::path kShared = "../shared/data";

struct ReferenceTag {
  int id;
  std::array<Eigen::Vector2d, 4> corners;  // libapriltag's coordinates (pixel centres at +0.5)
};

std::vector<ReferenceTag> ReadReference(const fs::path& path) {
  std::vector<ReferenceTag> tags;
  std::ifstream in(path);
  std::string line;
  const std::regex pattern(R"((\d+),\s*\(([-\d.]+) ([-\d.]+)\),\s*\(([-\d.]+) ([-\d.]+)\),\s*\(([-\d.]+) ([-\d.]+)\),\s*\(([-\d.]+) ([-\d.]+)\))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, pattern)) continue;
    ReferenceTag tag;
    tag.id = std::stoi(m[1]);
    for (int k = 0; k < 4; ++k) tag.corners[k] = Eigen::Vector2d(std::stod(m[2 + 2 * k]), std::stod(m[3 + 2 * k]));
    tags.push_back(tag);
  }
  return tags;
}

// The three public AprilTag photos of ../shared/data (libapriltag's own test data): the detection counts and every
// corner against the references made with quad_decimate 1, refine_edges 0, 2 bits corrected.
TEST(AprilTagDetector, MatchesTheReferenceDetectionsOnRealPhotos) {
  const fs::path folder = kShared / "apriltag_photos";
  P4D_SKIP_UNLESS_SHARED(folder);
  DetectionOptions options;
  options.quad_decimate = 1;
  options.refine_edges = false;
  options.max_hamming = 2;
  AprilTagDetector detector("tag36h11", options);
  const std::map<std::string, size_t> expected_counts = {
      {"33369213973_9d9bb4cc96_c", 12}, {"34085369442_304b6bafd9_c", 25}, {"34139872896_defdb2f8d9_c", 10}};
  for (const auto& [stem, count] : expected_counts) {
    const GreyImage image = LoadGreyImage((folder / (stem + ".jpg")).string());
    const std::vector<TagDetection> tags = detector.Detect(image.data.data(), image.width, image.height);
    const std::vector<ReferenceTag> reference = ReadReference(folder / (stem + ".txt"));
    ASSERT_EQ(reference.size(), count) << stem;
    EXPECT_EQ(tags.size(), count) << stem;
    // Match each reference tag to the detection with the nearest first corner (all ids are 0 in these photos).
    double worst = 0;
    for (const ReferenceTag& ref : reference) {
      double best = 1e9;
      const TagDetection* match = nullptr;
      for (const TagDetection& tag : tags) {
        const double d = (tag.corners[0] + Eigen::Vector2d(0.5, 0.5) - ref.corners[0]).norm();
        if (d < best) {
          best = d;
          match = &tag;
        }
      }
      ASSERT_NE(match, nullptr);
      EXPECT_EQ(match->id, ref.id);
      for (int k = 0; k < 4; ++k) {
        worst = std::max(worst, (match->corners[k] + Eigen::Vector2d(0.5, 0.5) - ref.corners[k]).norm());
      }
    }
    EXPECT_LT(worst, 0.2) << stem;
  }
}

TEST(DetectTarget, FindsTheOpenCvChessboardCorners) {
  const fs::path image_path = kShared / "opencv_chessboard_left" / "left01.jpg";
  P4D_SKIP_UNLESS_SHARED(image_path);
  CalibrationTarget target;
  target.type = CalibrationTarget::Type::kChessboard;
  target.rows = 6;
  target.cols = 9;
  target.square_size_m = 0.025;
  const TargetObservation observation = DetectTarget(target, LoadColorImage(image_path.string()), {}, nullptr);
  ASSERT_EQ(observation.point_ids.size(), 54u);
  EXPECT_EQ(observation.point_ids.front(), 0);
  EXPECT_EQ(observation.point_ids.back(), 53);
}

// A Kalibr AprilGrid (Kalibr's own target file) drawn by DrawTarget and seen in perspective, near (tags about 65 px
// wide, 6.5 px per bit) and far (about 30 px, 3 px per bit): every tag found and every corner in Kalibr's point
// order where the board frame puts it, within 0.1 px.
class KalibrAprilGridView : public ::testing::TestWithParam<std::array<cv::Point2f, 4>> {};

TEST_P(KalibrAprilGridView, EveryCornerFoundInKalibrsOrder) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "aprilgrid.yaml",
                     "target_type: 'aprilgrid'\ntagCols: 5\ntagRows: 4\ntagSize: 0.04\ntagSpacing: 0.3\n");
  const CalibrationTarget target = ReadTarget((dir / "aprilgrid.yaml").string());
  const double ppm = 4000;  // 16 px per bit in the drawing
  const ColorImage drawing = DrawTarget(target, ppm);
  const double outside_m = target.margin_m + target.tag_spacing_m;
  const double pattern_height_m = target.rows * target.tag_size_m + (target.rows - 1) * target.tag_spacing_m;
  // Board frame (x right, y up as printed) -> drawing pixels (OpenCV's convention: pixel centres at integers).
  auto drawing_pixel = [&](const Eigen::Vector3d& p) {
    return cv::Point2d((outside_m + p.x()) * ppm - 0.5, (outside_m + pattern_height_m - p.y()) * ppm - 0.5);
  };
  cv::Mat grey_drawing(drawing.height, drawing.width, CV_8UC1);
  for (int i = 0; i < drawing.width * drawing.height; ++i) grey_drawing.data[i] = drawing.rgb[3 * i];
  // A view in perspective: the drawing's corners to a quadrilateral of a 640 x 480 image.
  const std::vector<cv::Point2f> from = {{0, 0}, {static_cast<float>(drawing.width), 0},
                                         {static_cast<float>(drawing.width), static_cast<float>(drawing.height)},
                                         {0, static_cast<float>(drawing.height)}};
  const std::vector<cv::Point2f> to(GetParam().begin(), GetParam().end());
  const cv::Mat homography = cv::getPerspectiveTransform(from, to);
  cv::Mat view;
  // Blurred before resampling so that the view is an area average of the drawing rather than aliased.
  cv::Mat smooth;
  const double drawing_px_per_view_px = drawing.width / cv::norm(to[1] - to[0]);
  cv::GaussianBlur(grey_drawing, smooth, cv::Size(0, 0), 0.6 * drawing_px_per_view_px);
  cv::warpPerspective(smooth, view, homography, cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 128);
  GreyImage image;
  image.width = view.cols;
  image.height = view.rows;
  image.data.assign(view.data, view.data + view.total());
  DetectionOptions options;
  AprilTagDetector detector(target.family, options, target.tag_border_bits());
  const TargetObservation observation = DetectTarget(target, image, options, &detector);
  EXPECT_EQ(observation.tags_accepted, 20);
  ASSERT_EQ(observation.point_ids.size(), 80u);
  const std::vector<Eigen::Vector3d> points = target.Points();
  double worst_px = 0;
  for (size_t i = 0; i < observation.point_ids.size(); ++i) {
    // warpPerspective's homography maps pixel centres to pixel centres.
    std::vector<cv::Point2d> in = {drawing_pixel(points[observation.point_ids[i]])}, out;
    cv::perspectiveTransform(in, out, homography);
    const Eigen::Vector2d expected(out[0].x, out[0].y);
    worst_px = std::max(worst_px, (observation.pixels[i] - expected).norm());
  }
  EXPECT_LT(worst_px, 0.1);
}

INSTANTIATE_TEST_SUITE_P(NearAndFar, KalibrAprilGridView,
                         ::testing::Values(std::array<cv::Point2f, 4>{{{60, 50}, {560, 90}, {520, 400}, {90, 440}}},
                                           std::array<cv::Point2f, 4>{
                                               {{200, 150}, {420, 170}, {400, 330}, {215, 345}}}));

TEST(DetectTarget, RejectsTagsCutByTheBorderAndCountsThem) {
  CalibrationTarget target;
  target.rows = 1;
  target.cols = 2;
  target.tag_size_m = 0.04;
  target.tag_spacing_m = 0.02;
  target.margin_m = 0.01;
  ColorImage image = DrawTarget(target, 2000);  // 2 tags, 80 px each, 20 px margin
  DetectionOptions options;
  AprilTagDetector detector("tag36h11", options);
  TargetObservation observation = DetectTarget(target, image, options, &detector);
  EXPECT_EQ(observation.tags_accepted, 2);
  EXPECT_EQ(observation.point_ids.size(), 8u);
  options.border_margin_px = 25;  // the tags' outer corners are 20 px from the border
  observation = DetectTarget(target, image, options, &detector);
  EXPECT_EQ(observation.tags_accepted, 0);
  EXPECT_EQ(observation.tags_rejected_border, 2);
}

}  // namespace
}  // namespace p4d
