#include <cmath>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "calib/calibrate.h"
#include "calib/detect.h"
#include "calib/detect_episode.h"
#include "core/error.h"
#include "core/random.h"
#include "core/test_util.h"
#include "geometry/frame_name.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d {
namespace {

namespace fs = std::filesystem;

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180 / M_PI;
}

// OpenCV's own calibration sample (../shared/data/opencv_chessboard_left) against OpenCV's published result:
// RMS 0.196334638 px, fx 532.80992189, fy 532.93346422.
TEST(RunCalibration, ReproducesOpenCvOnItsChessboardSample) {
  const fs::path folder = "../shared/data/opencv_chessboard_left";
  P4D_SKIP_UNLESS_SHARED(folder);
  CalibrationInput input;
  input.target.type = CalibrationTarget::Type::kChessboard;
  input.target.rows = 6;
  input.target.cols = 9;
  input.target.square_size_m = 1.0;  // units of squares, as the reference
  CalibrationCameraInput camera;
  camera.name = "left";
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof(name), "left%02d.jpg", i);
    const ColorImage image = LoadColorImage((folder / name).string());
    camera.width = image.width;
    camera.height = image.height;
    camera.views.push_back({i, DetectTarget(input.target, image, {}, nullptr)});
  }
  input.cameras.push_back(camera);
  const CalibrationResult result = RunCalibration(input, {}, nullptr);
  ASSERT_EQ(result.cameras.size(), 1u);
  const CameraCalibration& left = result.cameras[0];
  EXPECT_EQ(left.views_used, 13);
  EXPECT_NEAR(left.rms_px, 0.196334638, 0.01);
  EXPECT_NEAR(left.intrinsics.fx / 532.80992189, 1.0, 0.003);
  EXPECT_NEAR(left.intrinsics.fy / 532.93346422, 1.0, 0.003);
  EXPECT_GT(left.intrinsics_std[0], 0.0);  // covariance computed
  EXPECT_LT(left.intrinsics_std[0], 5.0);
}

struct BoardEpisode {
  Rig truth;
  CalibrationInput input;
};

// The rendered AprilTag board sample: three fixed cameras, 61 frames, exact rig.
BoardEpisode LoadBoardSample(const DetectionOptions& options) {
  BoardEpisode episode;
  const fs::path folder = "samples/apriltag_board";
  episode.truth = ReadRig((folder / "rig.yaml").string());
  episode.input.target = ReadTarget("samples/scenes/apriltag_board.yaml");
  AprilTagDetector detector(episode.input.target.family, options);
  for (const RigCamera& rig_camera : episode.truth.cameras) {
    CalibrationCameraInput camera;
    camera.name = rig_camera.name;
    camera.width = rig_camera.intrinsics.width;
    camera.height = rig_camera.intrinsics.height;
    for (int f = 0; f < 61; ++f) {
      const std::string name = FrameFileName(f);
      const ColorImage image = LoadColorImage((folder / rig_camera.name / "rgb" / name).string());
      camera.views.push_back({f, DetectTarget(episode.input.target, image, options, &detector)});
    }
    episode.input.cameras.push_back(camera);
  }
  return episode;
}

// Detection of the 183 images takes seconds: shared by the tests below.
const BoardEpisode& BoardSample() {
  static const BoardEpisode episode = LoadBoardSample({});
  return episode;
}

TEST(RunCalibration, RecoversTheRenderedRigExactly) {
  const BoardEpisode& episode = BoardSample();
  CalibrationOptions options;
  options.world = WorldFrame::kCamera;
  options.world_camera = "cam_left";
  const CalibrationResult result = RunCalibration(episode.input, options, nullptr);
  ASSERT_EQ(result.cameras.size(), 3u);
  const Eigen::Isometry3d truth_left = *episode.truth.cameras[0].static_world_from_camera;
  for (size_t c = 0; c < 3; ++c) {
    const CameraCalibration& camera = result.cameras[c];
    const RigCamera& truth = episode.truth.cameras[c];
    SCOPED_TRACE(camera.name);
    EXPECT_LT(camera.rms_px, 0.3);
    EXPECT_NEAR(camera.intrinsics.fx / truth.intrinsics.fx, 1.0, 0.001);
    EXPECT_NEAR(camera.intrinsics.fy / truth.intrinsics.fy, 1.0, 0.001);
    // Extrinsics relative to cam_left (the world frame here) against the truth's.
    const Eigen::Isometry3d expected = truth_left.inverse() * *truth.static_world_from_camera;
    EXPECT_LT((camera.world_from_camera.translation() - expected.translation()).norm(), 0.001);
    EXPECT_LT(AngleDeg(camera.world_from_camera.linear(), expected.linear()), 0.05);
  }
}

// The same with 0.5 px Gaussian noise on every corner (seeded): the errors docs/benchmarks.md states.
TEST(RunCalibration, HalfPixelCornerNoiseKeepsTheRigWithinMillimetres) {
  BoardEpisode episode = BoardSample();
  Random noise{7};
  for (CalibrationCameraInput& camera : episode.input.cameras) {
    for (CalibrationView& view : camera.views) {
      for (Eigen::Vector2d& pixel : view.observation.pixels) pixel += 0.5 * Eigen::Vector2d(noise.Normal(), noise.Normal());
    }
  }
  CalibrationOptions options;
  options.world_camera = "cam_left";
  const CalibrationResult result = RunCalibration(episode.input, options, nullptr);
  const Eigen::Isometry3d truth_left = *episode.truth.cameras[0].static_world_from_camera;
  for (size_t c = 0; c < 3; ++c) {
    const CameraCalibration& camera = result.cameras[c];
    const RigCamera& truth = episode.truth.cameras[c];
    const Eigen::Isometry3d expected = truth_left.inverse() * *truth.static_world_from_camera;
    const double t_mm = 1000 * (camera.world_from_camera.translation() - expected.translation()).norm();
    const double r_deg = AngleDeg(camera.world_from_camera.linear(), expected.linear());
    const double f_rel = std::max(std::abs(camera.intrinsics.fx / truth.intrinsics.fx - 1),
                                  std::abs(camera.intrinsics.fy / truth.intrinsics.fy - 1));
    std::printf("0.5 px noise: %s RMS %.3f px, position %.2f mm, rotation %.3f deg, focal %.3f %% (std fx %.2f px)\n",
                camera.name.c_str(), camera.rms_px, t_mm, r_deg, 100 * f_rel, camera.intrinsics_std[0]);
    EXPECT_NEAR(camera.rms_px, 0.5 * std::sqrt(2.0), 0.1);  // the noise itself
    EXPECT_LT(t_mm, 3.0);
    EXPECT_LT(r_deg, 0.2);
    EXPECT_LT(f_rel, 0.005);
  }
}

// A tag fixed in the scene as the world frame: here tag 0 of the board at frame 0, whose pose the calibration
// also knows through the board (tag centre (0.02, 0.02) in the board frame; tag frame y up, z out of the tag).
TEST(LocateWorldTag, AgreesWithTheBoardPoseForTheSameTag) {
  const BoardEpisode& episode = BoardSample();
  CalibrationOptions options;
  options.world_camera = "cam_left";
  const CalibrationResult result = RunCalibration(episode.input, options, nullptr);
  std::vector<std::vector<std::array<Eigen::Vector2d, 4>>> corners(3);
  for (size_t c = 0; c < 3; ++c) {
    const TargetObservation& o = episode.input.cameras[c].views[0].observation;
    std::map<int, Eigen::Vector2d> by_id;
    for (size_t i = 0; i < o.point_ids.size(); ++i) by_id[o.point_ids[i]] = o.pixels[i];
    if (by_id.count(0) && by_id.count(1) && by_id.count(2) && by_id.count(3)) {
      corners[c].push_back({by_id[3], by_id[2], by_id[1], by_id[0]});  // libapriltag's order p[0..3]
    }
  }
  const Eigen::Isometry3d world_from_tag = LocateWorldTag(result.cameras, corners, 0.04);
  Eigen::Isometry3d board_from_tag = Eigen::Isometry3d::Identity();
  board_from_tag.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  board_from_tag.translation() = Eigen::Vector3d(0.02, 0.02, 0);
  const Eigen::Isometry3d expected = result.world_from_board.at(0) * board_from_tag;
  EXPECT_LT((world_from_tag.translation() - expected.translation()).norm(), 0.002);
  EXPECT_LT(AngleDeg(world_from_tag.linear(), expected.linear()), 1.0);
  EXPECT_INPUT_ERROR(LocateWorldTag(result.cameras, {{}, {}, {}}, 0.04), "world tag was not seen");
}

CalibrationCameraInput FakeCamera(const std::string& name, const CalibrationCameraInput& source,
                                  const std::vector<int>& keep) {
  CalibrationCameraInput camera = source;
  camera.name = name;
  camera.views.clear();
  for (int v : keep) camera.views.push_back(source.views[v]);
  return camera;
}

// Moving the world frame moves every camera (result and rig) and every board pose with it.
TEST(ChangeWorldFrame, PremultipliesEveryWorldPose) {
  CalibrationResult result;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.translate(Eigen::Vector3d(0.1, 0.2, 0.3));
  for (const char* name : {"a", "b"}) {
    CameraCalibration camera;
    camera.name = name;
    camera.world_from_camera = world_from_camera;
    result.cameras.push_back(camera);
    RigCamera rig_camera;
    rig_camera.name = name;
    rig_camera.static_world_from_camera = world_from_camera;
    result.rig.cameras.push_back(rig_camera);
    world_from_camera.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  }
  result.world_from_board[4] = Eigen::Isometry3d(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  const CalibrationResult before = result;
  const Eigen::Isometry3d new_from_old(Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  ChangeWorldFrame(new_from_old, &result);
  for (size_t c = 0; c < 2; ++c) {
    const Eigen::Matrix4d expected = (new_from_old * before.cameras[c].world_from_camera).matrix();
    EXPECT_TRUE(result.cameras[c].world_from_camera.matrix().isApprox(expected));
    EXPECT_TRUE(result.rig.cameras[c].static_world_from_camera->matrix().isApprox(expected));
  }
  EXPECT_TRUE(result.world_from_board.at(4).matrix().isApprox((new_from_old * before.world_from_board.at(4)).matrix()));
}

TEST(RunCalibration, RefusesInputThatCannotGiveAGoodAnswer) {
  const BoardEpisode& episode = BoardSample();
  const CalibrationCameraInput& left = episode.input.cameras[0];
  // A camera that never sees the target.
  CalibrationInput input = episode.input;
  for (CalibrationView& view : input.cameras[2].views) view.observation = {};
  EXPECT_INPUT_ERROR(RunCalibration(input, {}, nullptr), "camera 'cam_right' never sees the target");
  // Too few views.
  input = episode.input;
  input.cameras[1] = FakeCamera("cam_centre", episode.input.cameras[1], {0, 1});
  EXPECT_INPUT_ERROR(RunCalibration(input, {}, nullptr), "camera 'cam_centre': expected at least 4 views");
  // Views that are all the same.
  input = episode.input;
  input.cameras[0] = FakeCamera("cam_left", left, {0, 0, 0, 0, 0});
  for (size_t v = 0; v < 5; ++v) input.cameras[0].views[v].frame = static_cast<int64_t>(v);
  EXPECT_INPUT_ERROR(RunCalibration(input, {}, nullptr), "camera 'cam_left': the views are nearly the same");
  // A camera whose frames are never shared with the others.
  input = episode.input;
  input.cameras.resize(2);
  CalibrationCameraInput lonely = episode.input.cameras[1];
  lonely.name = "lonely";
  for (CalibrationView& view : lonely.views) view.frame += 1000;
  input.cameras[1] = lonely;
  EXPECT_INPUT_ERROR(RunCalibration(input, {}, nullptr), "camera 'lonely' is not connected to camera 'cam_left'");
}

TEST(CalibrationOptions, CheckNamesTheFieldAndItsRule) {
  CalibrationOptions options;
  options.min_points_per_view = 3;
  EXPECT_INPUT_ERROR(options.Check(), "CalibrationOptions.min_points_per_view = 3 (must be >= 4)");
  options = {};
  options.min_views = 2;  // enough only with fixed intrinsics
  EXPECT_INPUT_ERROR(options.Check(), "CalibrationOptions.min_views = 2 (must be >= 3 when intrinsics are estimated)");
  options.fix_intrinsics = true;
  options.Check();
  DetectionOptions detection;
  detection.threads = 0;
  EXPECT_INPUT_ERROR(detection.Check(), "DetectionOptions.threads = 0 (must be in [1, 64])");
  EpisodeDetectionOptions episode_detection;
  episode_detection.corner_noise_px = -1;
  EXPECT_INPUT_ERROR(episode_detection.Check(), "EpisodeDetectionOptions.corner_noise_px = -1 (must be >= 0");
}

}  // namespace
}  // namespace p4d
