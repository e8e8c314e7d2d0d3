#include "geometry/rig.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/rigid.h"

namespace p4d {
namespace {
using testing::TempDir;
using testing::WriteText;

Rig TwoCameraRig() {
  Rig rig;
  RigCamera fixed;
  fixed.name = "front";
  fixed.intrinsics = {640, 480, 525.5, 524.25, 319.75, 241.125, DistortionModel::kOpenCv,
                      {-0.1, 0.02, 0.001, -0.0005, 0.003}};
  fixed.depth_scale_m = 0.001;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.5, -0.25, 1.125);
  fixed.static_world_from_camera = pose;
  RigCamera wrist;
  wrist.name = "wrist";
  wrist.intrinsics = {320, 240, 300, 300, 160, 120, DistortionModel::kNone, {0, 0, 0, 0, 0}};
  wrist.depth_scale_m = 0.0002;
  wrist.poses_file = "wrist/poses.txt";
  for (int frame = 0; frame < 3; ++frame) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(0.1 * frame, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(0.1 * frame, 0.2, 0.3);
    wrist.world_from_camera_per_frame[frame] = p;
  }
  rig.cameras = {fixed, wrist};
  return rig;
}

TEST(Rig, WriteReadRoundTripIsExact) {
  const auto dir = TempDir();
  const Rig rig = TwoCameraRig();
  WriteRig(rig, (dir / "rig.yaml").string());
  const Rig back = ReadRig((dir / "rig.yaml").string());
  ASSERT_EQ(back.cameras.size(), 2u);
  const RigCamera& front = back.cameras[0];
  EXPECT_EQ(front.name, "front");
  EXPECT_EQ(front.intrinsics.width, 640);
  EXPECT_EQ(front.intrinsics.fx, 525.5);
  EXPECT_EQ(front.intrinsics.cy, 241.125);
  EXPECT_EQ(front.intrinsics.distortion, rig.cameras[0].intrinsics.distortion);
  EXPECT_EQ(front.depth_scale_m, 0.001);
  ASSERT_FALSE(front.is_moving());
  EXPECT_LT((front.static_world_from_camera->matrix() - rig.cameras[0].static_world_from_camera->matrix())
                .cwiseAbs().maxCoeff(), 1e-15);
  const RigCamera& wrist = back.cameras[1];
  ASSERT_TRUE(wrist.is_moving());
  EXPECT_EQ(wrist.intrinsics.distortion_model, DistortionModel::kNone);
  ASSERT_EQ(wrist.world_from_camera_per_frame.size(), 3u);
  EXPECT_LT((wrist.WorldFromCamera(2).matrix() - rig.cameras[1].world_from_camera_per_frame.at(2).matrix())
                .cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_INPUT_ERROR(wrist.WorldFromCamera(7), "frame 7");
}

const char* kValidCamera = R"(format_version: 1
cameras:
  - name: cam0
    width: 640
    height: 480
    fx: 500
    fy: 500
    cx: 320
    cy: 240
    depth_scale_m: 0.001
    world_from_camera: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ReadRig, AcceptsMinimalCamera) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", kValidCamera);
  const Rig rig = ReadRig((dir / "rig.yaml").string());
  EXPECT_EQ(rig.cameras[0].intrinsics.distortion_model, DistortionModel::kNone);
}

TEST(ReadRig, MissingFileIsInputError) {
  EXPECT_INPUT_ERROR(ReadRig("/nonexistent/rig.yaml"), "/nonexistent/rig.yaml: file: expected an existing YAML file");
}

TEST(ReadRig, MissingFieldNamesCameraAndField) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "    fy: 500\n", ""));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "rig.yaml: cameras[0].fy: expected a value, found nothing");
}

TEST(ReadRig, WronglyTypedFieldNamesFoundValue) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "width: 640", "width: wide"));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()),
                     "cameras[0].width: expected an integer number of pixels, found 'wide'");
}

TEST(ReadRig, NonRigidTransformIsRejected) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "[1, 0, 0, 0], [0, 1, 0, 0]", "[2, 0, 0, 0], [0, 1, 0, 0]"));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()),
                     "cameras[0].world_from_camera: expected a rigid 4x4 transform, found rotation block not orthonormal");
}

TEST(ReadRig, ReflectionIsRejected) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "[0, 0, 1, 0], [0, 0, 0, 1]", "[0, 0, -1, 0], [0, 0, 0, 1]"));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "found a reflection");
}

TEST(ReadRig, NegativeFocalLengthIsRejected) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "fx: 500", "fx: -500"));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "fx: expected a focal length of at least 1 pixel, found -500");
}

TEST(ReadRig, UnknownFormatVersionIsRejected) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", Replace(kValidCamera, "format_version: 1", "format_version: 9"));
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "format_version: expected 1, found 9");
}

TEST(ReadRig, DuplicateCameraNamesAreRejected) {
  const auto dir = TempDir();
  std::string text = kValidCamera;
  text += std::string(kValidCamera).substr(std::string(kValidCamera).find("  - name"));
  WriteText(dir / "rig.yaml", text);
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "expected a unique camera name, found 'cam0' twice");
}

TEST(ReadRig, YamlSyntaxErrorNamesLine) {
  const auto dir = TempDir();
  WriteText(dir / "rig.yaml", "format_version: 1\ncameras: [\n");
  EXPECT_INPUT_ERROR(ReadRig((dir / "rig.yaml").string()), "YAML syntax: expected valid YAML, found an error at line");
}

TEST(ReadRig, TakesIntrinsicsFromRosCameraInfoFile) {
  const auto dir = TempDir();
  // As written by ROS camera_calibration_parsers.
  WriteText(dir / "cam0_info.yaml", R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [612.5, 0, 321.25, 0, 611.75, 238.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.1, -0.2, 0.001, 0.002, 0.05]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [612.5, 0, 321.25, 0, 0, 611.75, 238.5, 0, 0, 0, 1, 0]
)");
  std::string rig = Replace(kValidCamera, "    width: 640\n    height: 480\n    fx: 500\n    fy: 500\n    cx: 320\n    cy: 240\n",
                            "    intrinsics_file: cam0_info.yaml\n");
  WriteText(dir / "rig.yaml", rig);
  const CameraIntrinsics k = ReadRig((dir / "rig.yaml").string()).cameras[0].intrinsics;
  EXPECT_EQ(k.fx, 612.5);
  EXPECT_EQ(k.fy, 611.75);
  EXPECT_EQ(k.cx, 321.25);
  EXPECT_EQ(k.cy, 238.5);
  EXPECT_EQ(k.distortion_model, DistortionModel::kOpenCv);
  EXPECT_EQ(k.distortion[4], 0.05);
}

TEST(IntrinsicsFile, ReadsOpenCvCalibrationSampleOutput) {
  const auto dir = TempDir();
  // The layout OpenCV's calibration sample writes.
  WriteText(dir / "out_camera_data.yml", R"(%YAML:1.0
---
calibration_time: "Sat 12 Dec 2026"
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 1.
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.3280992189e+02, 0., 3.424952186e+02, 0., 5.3293346422e+02, 2.338879292e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -2.81325576e-01, 2.91130406e-02, 1.2123433e-03, -1.40825372e-04, 1.54865844e-01 ]
avg_reprojection_error: 1.9633463800000000e-01
)");
  const CameraIntrinsics k = ReadIntrinsicsFile((dir / "out_camera_data.yml").string());
  EXPECT_EQ(k.width, 640);
  EXPECT_DOUBLE_EQ(k.fx, 532.80992189);
  EXPECT_DOUBLE_EQ(k.cy, 233.8879292);
  EXPECT_DOUBLE_EQ(k.distortion[0], -0.281325576);
  EXPECT_DOUBLE_EQ(k.distortion[4], 0.154865844);
}

TEST(IntrinsicsFile, OpenCvAndRosRoundTrips) {
  const auto dir = TempDir();
  const CameraIntrinsics k = TwoCameraRig().cameras[0].intrinsics;
  WriteOpenCvIntrinsics(k, (dir / "k.yml").string());
  WriteRosCameraInfo(k, "front", (dir / "k_ros.yaml").string());
  for (const char* name : {"k.yml", "k_ros.yaml"}) {
    const CameraIntrinsics back = ReadIntrinsicsFile((dir / name).string());
    EXPECT_EQ(back.width, k.width) << name;
    EXPECT_EQ(back.height, k.height) << name;
    EXPECT_DOUBLE_EQ(back.fx, k.fx) << name;
    EXPECT_DOUBLE_EQ(back.fy, k.fy) << name;
    EXPECT_DOUBLE_EQ(back.cx, k.cx) << name;
    EXPECT_DOUBLE_EQ(back.cy, k.cy) << name;
    for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(back.distortion[i], k.distortion[i]) << name << " " << i;
  }
}

TEST(PoseFile, MalformedLineNamesLine) {
  const auto dir = TempDir();
  WriteText(dir / "poses.txt", "# frame tx ty tz qx qy qz qw\n0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n");
  EXPECT_INPUT_ERROR(ReadPoseFile((dir / "poses.txt").string()), "poses.txt: line 3: expected 'frame tx ty tz qx qy qz qw'");
}

TEST(IsRigid, RejectsBadLastRow) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(3, 0) = 0.5;
  std::string why;
  EXPECT_FALSE(IsRigid(m, 1e-6, &why));
  EXPECT_NE(why.find("last row"), std::string::npos);
}

}  // namespace
}  // namespace p4d
