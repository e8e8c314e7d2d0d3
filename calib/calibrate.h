// Calibration of a fixed multi-camera rig from views of a calibration target (`p4d calibrate`).
//
// Every camera sees the target in some of its images; images with the same frame number were taken at the same
// time, so the board has one pose per frame shared by all cameras. The solve:
//  1. per camera, intrinsics and board poses from OpenCV's calibrateCamera (or, with fixed intrinsics, solvePnP);
//  2. camera-to-camera transforms from frames seen by two cameras, chained outwards from the reference camera
//     along the view graph; a board pose per frame;
//  3. one Ceres problem over every camera's intrinsics (fx fy cx cy, k1 k2 p1 p2 [k3]; optionally held fixed),
//     every camera's pose and every frame's board pose, with a robust (Huber) loss on reprojection errors;
//     observations beyond the outlier threshold are removed and the problem solved again;
//  4. Ceres' covariance of the estimated parameters, scaled by the residual variance, for standard deviations.
// The world frame is then fixed: a camera's frame, the board frame at a chosen frame, or a given
// world_from_camera for one camera (e.g. from hand-eye calibration).
//
// It refuses to return a bad answer: a camera that never sees the target, too few views, views whose board
// orientations are all nearly the same, or a camera not connected to the reference camera through shared views
// are InputErrors naming the camera, and no rig is produced.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "calib/detect.h"
#include "calib/target.h"
#include "core/options.h"
#include "core/progress.h"
#include "geometry/camera.h"
#include "geometry/rig.h"

namespace p4d {

struct CalibrationView {
  int64_t frame = 0;               // frame number (same number = same time in every camera)
  TargetObservation observation;   // the target points found in this camera's image of the frame
};

struct CalibrationCameraInput {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<CalibrationView> views;  // views with and without the target (empty observations count as unseen)
  std::optional<CameraIntrinsics> known_intrinsics;  // used when CalibrationOptions.fix_intrinsics
};

struct CalibrationInput {
  CalibrationTarget target;
  std::vector<CalibrationCameraInput> cameras;
};

// The world frame of a calibration: kCamera = the frame of CalibrationOptions.world_camera (default the first
// camera); kBoard = the board frame at frame world_frame; kGiven = world_from_camera_given is the pose of
// world_camera; kTag = a tag fixed in the scene: RunCalibration works in world_camera's frame as for kCamera and the
// caller moves the result into the tag's frame (LocateWorldTag, ChangeWorldFrame).
enum class WorldFrame { kCamera, kBoard, kGiven, kTag };

inline const std::vector<Choice<WorldFrame>> kWorldFrameChoices = {{"camera", WorldFrame::kCamera},
                                                                   {"board", WorldFrame::kBoard},
                                                                   {"given", WorldFrame::kGiven},
                                                                   {"tag", WorldFrame::kTag}};

struct CalibrationOptions {
  bool fix_intrinsics = false;  // hold every camera's intrinsics at known_intrinsics (sensor-provided)
  bool k3 = true;               // estimate k3 (else k1 k2 p1 p2 only, k3 = 0)
  int min_views = 4;            // >= 3 unless fix_intrinsics
  int min_points_per_view = 8;
  double min_view_angle_deg = 10;
  double loss_scale_px = 1.0;
  double outlier_threshold_px = 2.0;
  double outlier_mad_scale = 5.0;
  int max_iterations = 200;
  bool compute_covariance = true;
  WorldFrame world = WorldFrame::kCamera;
  std::string world_camera;  // empty = the first camera
  int64_t world_frame = -1;
  // kGiven: the pose of world_camera (not a flag: `p4d calibrate` reads it from --given-rig).
  Eigen::Isometry3d world_from_camera_given = Eigen::Isometry3d::Identity();

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON report.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  // Throws InputError "CalibrationOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

template <typename Visit>
void CalibrationOptions::VisitFields(Visit&& visit) {
  visit(Field<bool>{"fix_intrinsics", &fix_intrinsics, "Hold intrinsics at those of INPUT's rig.yaml"});
  visit(Field<bool>{"k3", &k3, "Estimate distortion k3; --no- estimates k1 k2 p1 p2 only (k3 = 0)"});
  visit(Field<int>{"min_views", &min_views,
                   "Views with the target needed per camera, >= 1 (>= 3 unless --fix-intrinsics)", AtLeast(1)});
  visit(Field<int>{"min_points_per_view", &min_points_per_view, "Target points a view needs to be used, >= 4",
                   AtLeast(4)});
  visit(Field<double>{"min_view_angle_deg", &min_view_angle_deg,
                      "Board orientations per camera must span this, degrees, >= 0", AtLeast(0)});
  visit(Field<double>{"loss_scale_px", &loss_scale_px, "Huber loss scale, pixels, > 0", Above(0)});
  visit(Field<double>{"outlier_threshold_px", &outlier_threshold_px,
                      "Observations beyond this error (or beyond the robust threshold, if larger) are removed before "
                      "the final solve, pixels, > 0",
                      Above(0)});
  visit(Field<double>{"outlier_mad_scale", &outlier_mad_scale,
                      "Robust outlier threshold per camera: median + this x 1.4826 x MAD of the reprojection errors "
                      "(at least --outlier-threshold-px), >= 0 (0 = the fixed threshold only)",
                      AtLeast(0, "0 = the fixed threshold only")});
  visit(Field<int>{"max_iterations", &max_iterations, "Ceres iterations per solve, >= 1", AtLeast(1)});
  visit(Field<bool>{"compute_covariance", &compute_covariance,
                    "Standard deviations of the estimated parameters (Ceres' covariance); --no- skips them"});
  visit(EnumField<WorldFrame>{
      "world", &world,
      "World frame: camera (--world-camera's frame), board (the board at --world-frame), given (--world-camera's "
      "pose in --given-rig) or tag (a tag fixed in the scene, --world-tag-id, --world-tag-size-m)",
      kWorldFrameChoices});
  visit(Field<std::string>{"world_camera", &world_camera,
                           "Camera of --world camera / given / tag (default the first)"});
  visit(Field<int64_t>{"world_frame", &world_frame, "Frame of --world board (-1: the frame most cameras see)",
                       AtLeast(-1, "-1 = the frame most cameras see")});
}

struct ViewResidual {
  int64_t frame = 0;
  std::vector<int> point_ids;
  std::vector<Eigen::Vector2d> detected_px;
  std::vector<Eigen::Vector2d> reprojected_px;
  std::vector<bool> inlier;
  double rms_px = 0;  // over the inliers
};

struct CameraCalibration {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  double rms_px = 0;            // over all inlier observations of the camera
  int views_used = 0;
  int views_without_target = 0;
  int observations = 0;         // inlier target points
  int outliers = 0;
  double outlier_threshold_px = 0;  // the threshold used for this camera (robust or fixed, pixels)
  // Standard deviations (0 when not estimated): fx fy cx cy k1 k2 p1 p2 k3, then the camera pose's rotation
  // (degrees, about the world axes) and position (metres).
  std::array<double, 9> intrinsics_std{};
  Eigen::Vector3d rotation_std_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_std_m = Eigen::Vector3d::Zero();
  std::vector<ViewResidual> views;
};

struct CalibrationResult {
  Rig rig;  // intrinsics and static world_from_camera of every camera (depth scale left at the default)
  std::vector<CameraCalibration> cameras;
  std::map<int64_t, Eigen::Isometry3d> world_from_board;  // per frame seen by any camera
  double rms_px = 0;
  int iterations = 0;
  double initial_rms_px = 0;  // after the initialisation, before the joint solve
  bool covariance_ok = false;
};

CalibrationResult RunCalibration(const CalibrationInput& input, const CalibrationOptions& options,
                                 Progress* progress);

// A single AprilTag fixed in the scene (e.g. lying on the table) as the world frame: its pose in the rig's world
// frame from every calibrated camera that sees it (solvePnP on its four corners), combined as the medoid.
// Tag frame: origin at the tag's centre, x to the right and y up as the tag is printed, z out of the tag (up,
// for a tag on the table). `corners_per_view` holds, per camera, the tag's corners in libapriltag's order for each
// image in which it was seen. Throws InputError when no camera saw the tag.
Eigen::Isometry3d LocateWorldTag(const std::vector<CameraCalibration>& cameras,
                                 const std::vector<std::vector<std::array<Eigen::Vector2d, 4>>>& corners_per_view,
                                 double tag_size_m);

// Re-expresses a calibration in another world frame: every world_from_camera (of the cameras and of the rig) and
// every world_from_board becomes new_world_from_world * it. With LocateWorldTag(...).inverse() the world tag's
// frame becomes the world frame.
void ChangeWorldFrame(const Eigen::Isometry3d& new_world_from_world, CalibrationResult* result);

// The reference: OpenCV's calibrateCamera run per camera on the same observations (intrinsics and per-view
// board poses only, no rig). Returns each camera's RMS reprojection error in pixels. For benchmarks and
// cross-checks.
std::vector<double> CalibrateEachCameraWithOpenCv(const CalibrationInput& input, int min_points_per_view = 8);

}  // namespace p4d
