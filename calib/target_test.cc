#include <cmath>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include "calib/target.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

using testing::TempDir;
using testing::WriteText;

const char* kGrid =
    "format_version: 1\ntype: apriltag_grid\nrows: 2\ncols: 3\ntag_size_m: 0.04\ntag_spacing_m: 0.012\n"
    "margin_m: 0.02\nfirst_id: 5\n";

TEST(Target, ReadsAprilTagGridAndPlacesCorners) {
  const auto dir = TempDir();
  WriteText(dir / "grid.yaml", kGrid);
  const CalibrationTarget target = ReadTarget((dir / "grid.yaml").string());
  EXPECT_EQ(target.num_tags(), 6);
  EXPECT_EQ(target.family, "tag36h11");
  const auto corners = target.TagCorners(4);  // row 1, column 1
  EXPECT_TRUE(corners[0].isApprox(Eigen::Vector3d(0.052, 0.052, 0)));
  EXPECT_TRUE(corners[2].isApprox(Eigen::Vector3d(0.092, 0.092, 0)));
  EXPECT_EQ(target.Points().size(), 24u);
  EXPECT_TRUE(target.DrawnSize().isApprox(Eigen::Vector2d(0.184, 0.132)));
}

TEST(Target, BadFilesNameTheField) {
  const auto dir = TempDir();
  WriteText(dir / "mm.yaml", "format_version: 1\ntype: apriltag_grid\nrows: 2\ncols: 3\ntag_size_m: 40\n"
                             "tag_spacing_m: 0.012\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "mm.yaml").string()), "tag_size_m: expected metres");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "mm.yaml").string()), "millimetres by mistake");
  WriteText(dir / "grid.yaml", "format_version: 1\ntype: apriltag_grid\nrows: 2\ncols: 3\ntag_size_m: 0.04\n"
                               "tag_spacing_m: 0\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "grid.yaml").string()), "Kalibr");
  WriteText(dir / "missing.yaml", "format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "missing.yaml").string()), "square_size_m: expected a value");
  WriteText(dir / "family.yaml", std::string(kGrid) + "family: tag99h1\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "family.yaml").string()), "family: expected one of");
  WriteText(dir / "ids.yaml", "format_version: 1\ntype: apriltag_grid\nrows: 30\ncols: 30\ntag_size_m: 0.01\n"
                              "tag_spacing_m: 0.002\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "ids.yaml").string()), "first_id");
}

// The drawing is exact: libapriltag finds every tag with the right id, and its corners at the pixel positions
// the board frame predicts (pixel centres at integers: board x maps to (x + margin) * ppm - 0.5).
TEST(Target, DrawnGridIsDetectedWhereTheBoardFrameSaysInCornerOrder) {
  const auto dir = TempDir();
  WriteText(dir / "grid.yaml", kGrid);
  const CalibrationTarget target = ReadTarget((dir / "grid.yaml").string());
  const double ppm = 2000;  // 0.5 mm per pixel: 10 px per tag bit
  const ColorImage image = DrawTarget(target, ppm);
  ASSERT_EQ(image.width, 368);
  ASSERT_EQ(image.height, 264);
  image_u8_t* grey = image_u8_create(image.width, image.height);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) grey->buf[y * grey->stride + x] = image.rgb[3 * (y * image.width + x)];
  }
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->quad_decimate = 1;
  detector->refine_edges = 1;
  zarray_t* detections = apriltag_detector_detect(detector, grey);
  ASSERT_EQ(zarray_size(detections), 6);
  for (int k = 0; k < zarray_size(detections); ++k) {
    apriltag_detection_t* detection;
    zarray_get(detections, k, &detection);
    const int index = detection->id - target.first_id;
    ASSERT_GE(index, 0);
    ASSERT_LT(index, 6);
    const auto corners = target.TagCorners(index);
    // libapriltag's corner order p[0..3] is bottom-left, bottom-right, top-right, top-left of the upright tag
    // (tag frame (-1, 1), (1, 1), (1, -1), (-1, -1) with y down); ours is top-left, top-right, bottom-right,
    // bottom-left, so p[k] = ours[3 - k]. Checked here, used by the detector wrapper.
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d& expected = corners[3 - c];
      const double u = (expected.x() + target.margin_m) * ppm - 0.5, v = (expected.y() + target.margin_m) * ppm - 0.5;
      // libapriltag puts pixel centres at +0.5: subtract 0.5 for OpenCV's convention. Its quad fit on hard
      // synthetic edges is off by up to ~0.21 px in 3.3.
      EXPECT_NEAR(detection->p[c][0] - 0.5, u, 0.3) << "tag " << detection->id << " corner " << c;
      EXPECT_NEAR(detection->p[c][1] - 0.5, v, 0.3) << "tag " << detection->id << " corner " << c;
    }
  }
  apriltag_detections_destroy(detections);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
  image_u8_destroy(grey);
}

// Kalibr's own AprilGrid file as Kalibr reads it: its point order and positions (y up the rows as printed), and each
// tag's corners in libapriltag's order mapped to Kalibr's indices.
TEST(Target, ReadsKalibrAprilGridInKalibrsOrder) {
  const auto dir = TempDir();
  WriteText(dir / "aprilgrid.yaml",
            "target_type: 'aprilgrid' #gridtype\ntagCols: 5\ntagRows: 4\ntagSize: 0.04\ntagSpacing: 0.3\n");
  const CalibrationTarget target = ReadTarget((dir / "aprilgrid.yaml").string());
  EXPECT_EQ(target.type, CalibrationTarget::Type::kAprilGrid);
  EXPECT_EQ(target.num_tags(), 20);
  EXPECT_EQ(target.tag_border_bits(), 2);
  EXPECT_DOUBLE_EQ(target.tag_spacing_m, 0.012);
  const std::vector<Eigen::Vector3d> points = target.Points();
  ASSERT_EQ(points.size(), 80u);
  // Kalibr: 2 * tagCols = 10 points per row; point (r, c) at ((c / 2) * 1.3 + c % 2, (r / 2) * 1.3 + r % 2) x 0.04.
  EXPECT_TRUE(points[1].isApprox(Eigen::Vector3d(0.04, 0, 0)));
  EXPECT_TRUE(points[2].isApprox(Eigen::Vector3d(0.052, 0, 0)));
  EXPECT_TRUE(points[10].isApprox(Eigen::Vector3d(0, 0.04, 0)));
  EXPECT_TRUE(points[79].isApprox(Eigen::Vector3d(4 * 0.052 + 0.04, 3 * 0.052 + 0.04, 0)));
  // Tag 6 (tag row 1, column 1): Kalibr's base index 22; bottom-left, bottom-right, top-right, top-left.
  EXPECT_EQ(target.TagPointIds(6), (std::array<int, 4>{22, 23, 33, 32}));
  // Points of tag 6 from its ids: a 0.04 m square with its bottom-left corner at (0.052, 0.052).
  EXPECT_TRUE(points[22].isApprox(Eigen::Vector3d(0.052, 0.052, 0)));
  EXPECT_TRUE(points[33].isApprox(Eigen::Vector3d(0.092, 0.092, 0)));
  // P4D's own grids keep their order: top-left, top-right, bottom-right, bottom-left, p[k] = corner 3 - k.
  WriteText(dir / "grid.yaml", kGrid);
  EXPECT_EQ(ReadTarget((dir / "grid.yaml").string()).TagPointIds(1), (std::array<int, 4>{7, 6, 5, 4}));
}

TEST(Target, KalibrFilesNameTheField) {
  const auto dir = TempDir();
  WriteText(dir / "a.yaml", "target_type: aprilgrid\ntagCols: 5\ntagRows: 4\ntagSize: 40\ntagSpacing: 0.3\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "a.yaml").string()), "tagSize: expected metres");
  WriteText(dir / "b.yaml", "target_type: aprilgrid\ntagCols: 5\ntagRows: 4\ntagSize: 0.04\ntagSpacing: 1.5\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "b.yaml").string()), "tagSpacing: expected a fraction of tagSize in (0, 1]");
  WriteText(dir / "c.yaml", "target_type: aprilgrid\ntagCols: 5\ntagSize: 0.04\ntagSpacing: 0.3\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "c.yaml").string()), "tagRows");
  WriteText(dir / "d.yaml", "target_type: aprilgrid\ntagCols: 5\ntagRows: 4\ntagSize: 0.04\ntagSpacing: 0.3\n"
                            "codeOffset: 3\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "d.yaml").string()), "codeOffset: expected a field of a Kalibr aprilgrid target");
  WriteText(dir / "e.yaml", "target_type: checkerboard\ntargetCols: 9\ntargetRows: 6\nrowSpacingMeters: 0.03\n"
                            "colSpacingMeters: 0.04\n");
  EXPECT_INPUT_ERROR(ReadTarget((dir / "e.yaml").string()), "colSpacingMeters: expected rowSpacingMeters");
}

TEST(Target, DrawingRefusesFractionalPixels) {
  const auto dir = TempDir();
  WriteText(dir / "grid.yaml", kGrid);
  const CalibrationTarget target = ReadTarget((dir / "grid.yaml").string());
  EXPECT_INPUT_ERROR(DrawTarget(target, 1234.5), "must be whole");
  EXPECT_INPUT_ERROR(DrawTarget(target, 1100), "not a multiple of the 8 bits");  // 44 px per tag
  EXPECT_NO_THROW(DrawTarget(target, 1000));  // 40 px per tag, 5 per bit
}

}  // namespace
}  // namespace p4d
