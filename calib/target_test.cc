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
