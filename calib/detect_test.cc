#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "calib/detect.h"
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
