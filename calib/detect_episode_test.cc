#include <filesystem>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "calib/detect.h"
#include "calib/detect_episode.h"
#include "calib/target.h"
#include "core/error.h"
#include "core/random.h"
#include "core/test_util.h"
#include "geometry/image.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;

const fs::path kBoardImages = "samples/apriltag_board/cam_left/rgb";

// The first `count` images of the board sample's left camera.
std::map<int64_t, std::string> FirstBoardImages(size_t count) {
  std::map<int64_t, std::string> images = ListFrameImages(kBoardImages.string());
  while (images.size() > count) images.erase(std::prev(images.end()));
  return images;
}

TEST(ListFrameImages, KeysImagesByTheTrailingDigitsOfTheirNames) {
  const fs::path dir = testing::TempDir();
  testing::WriteText(dir / "000012.png", "");
  testing::WriteText(dir / "left3.jpg", "");
  testing::WriteText(dir / "right007.jpeg", "");
  testing::WriteText(dir / "notes.txt", "");
  const std::map<int64_t, std::string> images = ListFrameImages(dir.string());
  ASSERT_EQ(images.size(), 3u);
  EXPECT_EQ(images.at(3), (dir / "left3.jpg").string());
  EXPECT_EQ(images.at(7), (dir / "right007.jpeg").string());
  EXPECT_EQ(images.at(12), (dir / "000012.png").string());
}

TEST(ListFrameImages, BadFoldersNameTheProblem) {
  const fs::path dir = testing::TempDir();
  EXPECT_INPUT_ERROR(ListFrameImages((dir / "missing").string()), "images: expected a folder of images");
  EXPECT_INPUT_ERROR(ListFrameImages(dir.string()), "images: expected PNG or JPEG images, found none");
  testing::WriteText(dir / "left.png", "");
  EXPECT_INPUT_ERROR(ListFrameImages(dir.string()), "file name: expected a name ending in a frame number");
  fs::remove(dir / "left.png");
  testing::WriteText(dir / "000012.png", "");
  testing::WriteText(dir / "left12.jpg", "");
  EXPECT_INPUT_ERROR(ListFrameImages(dir.string()), "a second image of frame 12");
}

// The episode detector gives what DetectTarget gives image by image, with the counts summed, the image with the
// most target points kept, and the corners of a tag that is not on the target collected.
TEST(EpisodeDetector, DetectsEveryImageAsDetectTargetDoes) {
  // Rows 1-3 of the sample's 4 x 5 board (tags 5-19) as the target: tags 0-4 are other tags in the scene (ids below
  // the target's, so no sign of a larger grid; a target of rows 0-2 is refused, see the next test).
  CalibrationTarget target = ReadTarget("samples/scenes/apriltag_board.yaml");
  target.rows = 3;
  target.first_id = 5;
  EpisodeDetectionOptions options;
  options.world_tag_id = 2;
  EpisodeDetector detector(target, options);
  const std::map<int64_t, std::string> images = FirstBoardImages(4);
  const CameraDetections found = detector.Detect("cam_left", images, nullptr);

  EXPECT_EQ(found.camera.name, "cam_left");
  ASSERT_EQ(found.camera.views.size(), 4u);
  AprilTagDetector reference_detector(target.family, options.detection);
  CameraDetectionCounts expected;
  size_t best_points = 0;
  int64_t best_frame = -1;
  size_t world_tag_views = 0;
  size_t v = 0;
  for (const auto& [frame, path] : images) {
    const GreyImage image = LoadGreyImage(path);
    const TargetObservation o = DetectTarget(target, image, options.detection, &reference_detector);
    const CalibrationView& view = found.camera.views[v++];
    EXPECT_EQ(view.frame, frame);
    EXPECT_EQ(view.observation.point_ids, o.point_ids);
    EXPECT_EQ(view.observation.pixels, o.pixels);
    EXPECT_EQ(found.camera.width, image.width);
    EXPECT_EQ(found.camera.height, image.height);
    expected.tags_accepted += o.tags_accepted;
    expected.tags_other_ids += o.tags_other_ids;
    expected.images_with_target += o.empty() ? 0 : 1;
    if (o.point_ids.size() > best_points) {
      best_points = o.point_ids.size();
      best_frame = frame;
    }
    for (const TagDetection& tag : o.other_tags) world_tag_views += tag.id == 2 ? 1 : 0;
  }
  EXPECT_EQ(found.counts.images, 4);
  EXPECT_EQ(found.counts.images_with_target, expected.images_with_target);
  EXPECT_EQ(found.counts.tags_accepted, expected.tags_accepted);
  EXPECT_EQ(found.counts.tags_other_ids, expected.tags_other_ids);
  EXPECT_GT(found.counts.tags_other_ids, 0);
  ASSERT_TRUE(found.best_image.has_value());
  EXPECT_EQ(found.best_image->data, LoadGreyImage(images.at(best_frame)).data);
  EXPECT_GT(world_tag_views, 0u);
  EXPECT_EQ(found.world_tag_corners.size(), world_tag_views);
}

// A target file whose layout is not the board's: refused naming both (the ids would sit at the wrong places, or the
// board's last row would be taken for other tags).
TEST(EpisodeDetector, RefusesATargetLayoutTheTagsContradict) {
  for (const auto& [rows, cols] : {std::pair{3, 5}, std::pair{4, 4}, std::pair{4, 6}, std::pair{2, 10}}) {
    CalibrationTarget target = ReadTarget("samples/scenes/apriltag_board.yaml");
    target.rows = rows;
    target.cols = cols;
    EpisodeDetector detector(target, {});
    try {
      detector.Detect("cam_left", FirstBoardImages(4), nullptr);
      ADD_FAILURE() << rows << " x " << cols << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("found tags laid out as a 4 x 5 grid in 4 of 4 views"), std::string::npos)
          << e.what();
    }
  }
  // The board's own layout, and one more row than it has, are accepted (every tag seen is where the file says).
  for (int rows : {4, 5}) {
    CalibrationTarget target = ReadTarget("samples/scenes/apriltag_board.yaml");
    target.rows = rows;
    EXPECT_EQ(EpisodeDetector(target, {}).Detect("cam_left", FirstBoardImages(4), nullptr).camera.views.size(), 4u);
  }
}

// Corner noise: one seeded sequence, continued from camera to camera.
TEST(EpisodeDetector, AddsSeededNoiseContinuingAcrossCameras) {
  const CalibrationTarget target = ReadTarget("samples/scenes/apriltag_board.yaml");
  const std::map<int64_t, std::string> images = FirstBoardImages(1);
  const CameraDetections clean = EpisodeDetector(target, {}).Detect("a", images, nullptr);
  EpisodeDetectionOptions options;
  options.corner_noise_px = 0.5;
  options.noise_seed = 7;
  EpisodeDetector detector(target, options);
  const CameraDetections first = detector.Detect("a", images, nullptr);
  const CameraDetections second = detector.Detect("b", images, nullptr);
  Random noise{options.noise_seed};
  for (const CameraDetections* noisy : {&first, &second}) {
    const std::vector<Eigen::Vector2d>& pixels = noisy->camera.views[0].observation.pixels;
    const std::vector<Eigen::Vector2d>& truth = clean.camera.views[0].observation.pixels;
    ASSERT_EQ(pixels.size(), truth.size());
    ASSERT_FALSE(pixels.empty());
    for (size_t i = 0; i < pixels.size(); ++i) {
      Eigen::Vector2d expected = truth[i];
      expected += options.corner_noise_px * Eigen::Vector2d(noise.Normal(), noise.Normal());
      EXPECT_EQ(pixels[i], expected) << i;
    }
  }
}

TEST(EpisodeDetector, RefusesImagesOfDifferentSizes) {
  const fs::path dir = testing::TempDir();
  fs::copy_file(kBoardImages / "000000.png", dir / "000000.png");
  fs::copy_file("samples/tabletop_pick/front/rgb/000003.jpg", dir / "000001.jpg");
  EpisodeDetector detector(ReadTarget("samples/scenes/apriltag_board.yaml"), {});
  EXPECT_INPUT_ERROR(detector.Detect("a", ListFrameImages(dir.string()), nullptr),
                     "000001.jpg: image size: expected 640x480 like ");
}

}  // namespace
}  // namespace p4d
