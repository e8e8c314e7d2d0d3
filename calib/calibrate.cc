#include "calib/calibrate.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <set>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"

namespace p4d {

namespace {
// Views per camera that calibrateCamera needs to estimate intrinsics (with fixed intrinsics, one is enough).
constexpr int kMinViewsEstimatingIntrinsics = 3;
// The least spread of board orientations with which intrinsics are estimated, whatever min_view_angle_deg says:
// below it the views are copies of one (focal length and distance cannot be told apart).
constexpr double kMinSpreadEstimatingIntrinsicsDeg = 2.0;
// MAD to standard deviation of a normal distribution.
constexpr double kMadToSigma = 1.4826;
}  // namespace

void CalibrationOptions::Check() const {
  CheckFields(*this, "CalibrationOptions");
  CheckOption(fix_intrinsics || min_views >= kMinViewsEstimatingIntrinsics, "CalibrationOptions", "min_views",
              min_views, "must be >= 3 when intrinsics are estimated");
}

namespace {

// The joint problem's parameter blocks and residuals.
constexpr int kIntrinsicsSize = 9;  // fx fy cx cy (pixels), then k1 k2 p1 p2 k3 (OpenCV's distortion, unitless)
constexpr int kK3Index = 8;         // k3's index in an intrinsics block
constexpr int kDistortionSize = 5;  // k1 k2 p1 p2 k3, OpenCV's order
constexpr int kPoseSize = 6;        // angle-axis (radians), translation (metres)
constexpr int kResidualSize = 2;    // a target point's reprojection error in x and y, pixels
// calibrateCamera's dense solve grows with the cube of the number of views: a camera's intrinsics are initialised
// from at most this many views spread over the sequence, the other views' board poses by solvePnP.
constexpr size_t kMaxInitViews = 20;
// Ceres stops when the relative cost decrease, the relative step or the max-norm of the gradient falls below
// these (unitless); far below the defaults so that every solve converges fully.
constexpr double kFunctionTolerance = 1e-12;
constexpr double kParameterTolerance = 1e-12;
constexpr double kGradientTolerance = 1e-14;
constexpr int kSolverThreads = 1;  // Ceres threads of a solve: one, so that the solve is the same run to run
constexpr int kSolveSteps = 3;     // progress steps of "solve": the first solve, the final solve, the covariance
// Significant digits a standard deviation keeps: the covariance's last bits were seen to differ between two runs of
// the same calibration (its sparse factorisation's rounding), and a std is an estimate good to a few digits.
constexpr int kStdSignificantDigits = 6;

// `value` rounded to kStdSignificantDigits significant digits (0 stays 0).
double RoundStd(double value) {
  if (!(value > 0) || !std::isfinite(value)) return value;
  const double scale = std::pow(10.0, kStdSignificantDigits - 1 - std::floor(std::log10(value)));
  return std::round(value * scale) / scale;
}

double DegreesFromRadians(double angle_rad) { return angle_rad * 180 / M_PI; }

// OpenCV's pinhole + Brown-Conrady projection (k1 k2 p1 p2 k3) of a point in camera coordinates.
template <typename T>
void Project(const T* k, const T* p, T* uv) {
  const T x = p[0] / p[2], y = p[1] / p[2];
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k[4] + r2 * (k[5] + r2 * k[8]));
  const T xd = x * radial + T(2) * k[6] * x * y + k[7] * (r2 + T(2) * x * x);
  const T yd = y * radial + k[6] * (r2 + T(2) * y * y) + T(2) * k[7] * x * y;
  uv[0] = k[0] * xd + k[2];
  uv[1] = k[1] * yd + k[3];
}

// Residual of one target point: camera_from_ref (angle-axis, translation) and ref_from_board per frame.
struct ReprojectionError {
  ReprojectionError(const Eigen::Vector3d& point_in_board, const Eigen::Vector2d& pixel)
      : point_in_board_(point_in_board), pixel_(pixel) {}
  template <typename T>
  bool operator()(const T* intrinsics, const T* camera_from_ref, const T* ref_from_board, T* residual) const {
    const T board[3] = {T(point_in_board_.x()), T(point_in_board_.y()), T(point_in_board_.z())};
    T in_ref[3], in_camera[3];
    ceres::AngleAxisRotatePoint(ref_from_board, board, in_ref);
    for (int i = 0; i < 3; ++i) in_ref[i] += ref_from_board[3 + i];
    ceres::AngleAxisRotatePoint(camera_from_ref, in_ref, in_camera);
    for (int i = 0; i < 3; ++i) in_camera[i] += camera_from_ref[3 + i];
    T uv[2];
    Project(intrinsics, in_camera, uv);
    residual[0] = uv[0] - T(pixel_.x());
    residual[1] = uv[1] - T(pixel_.y());
    return true;
  }
  Eigen::Vector3d point_in_board_;
  Eigen::Vector2d pixel_;
};

using Pose = std::array<double, kPoseSize>;  // angle-axis, translation: target_from_source
using Intrinsics = std::array<double, kIntrinsicsSize>;  // fx fy cx cy k1 k2 p1 p2 k3

Pose ToPose(const Eigen::Isometry3d& t) {
  const Eigen::AngleAxisd aa(t.linear());
  const Eigen::Vector3d v = aa.axis() * aa.angle();
  return {v.x(), v.y(), v.z(), t.translation().x(), t.translation().y(), t.translation().z()};
}

Eigen::Isometry3d FromPose(const Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d v(p[0], p[1], p[2]);
  const double angle = v.norm();
  if (angle > 0) t.linear() = Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p[3], p[4], p[5]);
  return t;
}

Eigen::Isometry3d FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d rotation;
  cv::cv2eigen(r, rotation);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return t;
}

// The rotation "average" of a set of transforms: the one closest to all others (the medoid), robust enough for
// initialisation.
Eigen::Isometry3d Medoid(const std::vector<Eigen::Isometry3d>& transforms) {
  P4D_CHECK(!transforms.empty(), "medoid of nothing");
  size_t best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < transforms.size(); ++i) {
    double cost = 0;
    for (const Eigen::Isometry3d& other : transforms) {
      cost += Eigen::AngleAxisd(transforms[i].linear().transpose() * other.linear()).angle() +
              (transforms[i].translation() - other.translation()).norm();
    }
    if (cost < best_cost) {
      best_cost = cost;
      best = i;
    }
  }
  return transforms[best];
}

// One view's target points (board frame) and pixels as OpenCV's calibration functions take them.
void AppendOpenCvView(const std::vector<Eigen::Vector3d>& board_points, const TargetObservation& observation,
                      std::vector<std::vector<cv::Point3f>>* object_points,
                      std::vector<std::vector<cv::Point2f>>* image_points) {
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  for (size_t i = 0; i < observation.point_ids.size(); ++i) {
    const Eigen::Vector3d& p = board_points[observation.point_ids[i]];
    object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    image.emplace_back(static_cast<float>(observation.pixels[i].x()), static_cast<float>(observation.pixels[i].y()));
  }
  object_points->push_back(std::move(object));
  image_points->push_back(std::move(image));
}

struct UsedView {
  int64_t frame;
  const TargetObservation* observation;
  Eigen::Isometry3d camera_from_board;  // initial
};

// A camera's used views as OpenCV's calibration functions take them (board-frame points, pixels), in the order
// of its UsedViews.
struct OpenCvViews {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
};

// OpenCV's initial calibration of one camera: camera matrix, distortion, and each view's camera_from_board as
// rvec and tvec.
struct OpenCvCalibration {
  cv::Mat camera_matrix = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat distortion = cv::Mat::zeros(kDistortionSize, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
};

// The joint problem: per camera its used views, intrinsics and camera_from_ref; per frame the board pose; which
// observations are inliers; the Ceres problem of the last solve (for the covariance).
struct RigProblem {
  std::vector<Eigen::Vector3d> board_points;
  int reference = 0;                                     // the camera whose frame is "ref" (held fixed)
  std::vector<std::vector<UsedView>> used;               // [camera][view]
  std::vector<std::map<int64_t, size_t>> view_of_frame;  // [camera]: frame -> index into used[camera]
  std::vector<Intrinsics> intrinsics;                    // [camera]
  std::vector<Pose> camera_from_ref;                     // [camera]
  std::map<int64_t, Pose> ref_from_board;                // per frame seen by any camera
  std::vector<std::vector<std::vector<bool>>> inlier;    // [camera][view][point]
  std::unique_ptr<ceres::Problem> problem;

  int num_cameras() const { return static_cast<int>(used.size()); }

  // Reprojected minus detected pixel of point i of view v of camera c, pixels.
  Eigen::Vector2d ResidualPx(int c, size_t v, size_t i) const {
    const UsedView& view = used[c][v];
    const ReprojectionError error(board_points[view.observation->point_ids[i]], view.observation->pixels[i]);
    double r[kResidualSize];
    error(intrinsics[c].data(), camera_from_ref[c].data(), ref_from_board.at(view.frame).data(), r);
    return Eigen::Vector2d(r[0], r[1]);
  }

  // RMS reprojection error over the inliers of every camera, pixels.
  double RmsPx() const {
    double sum = 0;
    int64_t n = 0;
    for (int c = 0; c < num_cameras(); ++c) {
      for (size_t v = 0; v < used[c].size(); ++v) {
        for (size_t i = 0; i < inlier[c][v].size(); ++i) {
          if (!inlier[c][v][i]) continue;
          sum += ResidualPx(c, v, i).squaredNorm();
          ++n;
        }
      }
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  }
};

// The index of the reference camera: options.world_camera, default the first. InputError for an unknown name.
int ReferenceCamera(const CalibrationInput& input, const CalibrationOptions& options) {
  if (options.world_camera.empty()) return 0;
  int reference = -1;
  for (int c = 0; c < static_cast<int>(input.cameras.size()); ++c) {
    if (input.cameras[c].name == options.world_camera) reference = c;
  }
  if (reference < 0) {
    throw InputError("CalibrationOptions.world_camera = " + options.world_camera + " (not a camera of the input)");
  }
  return reference;
}

// ---- 1. Per camera: usable views and an initial calibration ----

// The views of `camera` with at least options.min_points_per_view target points, also appended to `cv_views`;
// the others are counted in out->views_without_target. InputError when there are fewer than options.min_views.
std::vector<UsedView> SelectViews(const CalibrationCameraInput& camera, const CalibrationOptions& options,
                                  const std::vector<Eigen::Vector3d>& board_points, OpenCvViews* cv_views,
                                  CameraCalibration* out) {
  std::vector<UsedView> used;
  for (const CalibrationView& view : camera.views) {
    if (static_cast<int>(view.observation.point_ids.size()) < options.min_points_per_view) {
      ++out->views_without_target;
      continue;
    }
    AppendOpenCvView(board_points, view.observation, &cv_views->object_points, &cv_views->image_points);
    used.push_back({view.frame, &view.observation, Eigen::Isometry3d::Identity()});
  }
  if (used.empty()) {
    throw InputError("calibration: camera '" + camera.name + "' never sees the target (" +
                     std::to_string(camera.views.size()) + " images, none with at least " +
                     std::to_string(options.min_points_per_view) + " target points)");
  }
  if (static_cast<int>(used.size()) < options.min_views) {
    throw InputError("calibration: camera '" + camera.name + "': expected at least " +
                     std::to_string(options.min_views) + " views with the target, found " +
                     std::to_string(used.size()));
  }
  return used;
}

// Fixed intrinsics: the camera's known intrinsics (distortion zero unless OpenCV's model) and every view's board
// pose by solvePnP. InputError when the camera has no known intrinsics.
OpenCvCalibration CalibrateWithKnownIntrinsics(const CalibrationCameraInput& camera, const OpenCvViews& views) {
  if (!camera.known_intrinsics) {
    throw InputError("calibration: camera '" + camera.name + "': fixed intrinsics requested but none given");
  }
  OpenCvCalibration calibration;
  cv::Mat& k = calibration.camera_matrix;
  const CameraIntrinsics& known = *camera.known_intrinsics;
  k.at<double>(0, 0) = known.fx;
  k.at<double>(1, 1) = known.fy;
  k.at<double>(0, 2) = known.cx;
  k.at<double>(1, 2) = known.cy;
  for (int i = 0; i < kDistortionSize; ++i) {
    calibration.distortion.at<double>(i) =
        known.distortion_model == DistortionModel::kOpenCv ? known.distortion[i] : 0.0;
  }
  for (size_t v = 0; v < views.object_points.size(); ++v) {
    cv::Mat rvec, tvec;
    cv::solvePnP(views.object_points[v], views.image_points[v], k, calibration.distortion, rvec, tvec, false,
                 cv::SOLVEPNP_ITERATIVE);
    calibration.rvecs.push_back(rvec);
    calibration.tvecs.push_back(tvec);
  }
  return calibration;
}

// Estimated intrinsics: calibrateCamera on at most kMaxInitViews views spread over the sequence, then the other
// views' board poses by solvePnP with those intrinsics.
OpenCvCalibration CalibrateFromSpreadViews(const CalibrationCameraInput& camera, const OpenCvViews& views,
                                           bool estimate_k3) {
  const std::vector<std::vector<cv::Point3f>>& object_points = views.object_points;
  const std::vector<std::vector<cv::Point2f>>& image_points = views.image_points;
  const int flags = estimate_k3 ? 0 : cv::CALIB_FIX_K3;
  std::vector<size_t> subset;
  for (size_t i = 0; i < std::min(kMaxInitViews, object_points.size()); ++i) {
    subset.push_back(i * object_points.size() / std::min(kMaxInitViews, object_points.size()));
  }
  std::vector<std::vector<cv::Point3f>> subset_object;
  std::vector<std::vector<cv::Point2f>> subset_image;
  for (size_t i : subset) {
    subset_object.push_back(object_points[i]);
    subset_image.push_back(image_points[i]);
  }
  OpenCvCalibration calibration;
  cv::Mat& k = calibration.camera_matrix;
  cv::Mat& dist = calibration.distortion;
  std::vector<cv::Mat> subset_rvecs, subset_tvecs;
  cv::calibrateCamera(subset_object, subset_image, cv::Size(camera.width, camera.height), k, dist, subset_rvecs,
                      subset_tvecs, flags);
  std::vector<cv::Mat>& rvecs = calibration.rvecs;
  std::vector<cv::Mat>& tvecs = calibration.tvecs;
  rvecs.resize(object_points.size());
  tvecs.resize(object_points.size());
  for (size_t j = 0; j < subset.size(); ++j) {
    rvecs[subset[j]] = subset_rvecs[j];
    tvecs[subset[j]] = subset_tvecs[j];
  }
  for (size_t v = 0; v < object_points.size(); ++v) {
    if (!rvecs[v].empty()) continue;
    cv::solvePnP(object_points[v], image_points[v], k, dist, rvecs[v], tvecs[v], false, cv::SOLVEPNP_ITERATIVE);
  }
  return calibration;
}

// OpenCV's camera matrix and distortion as an intrinsics block (k3 = 0 when OpenCV returned only four
// coefficients).
Intrinsics ToIntrinsics(const OpenCvCalibration& calibration) {
  const cv::Mat& k = calibration.camera_matrix;
  const cv::Mat& dist = calibration.distortion;
  constexpr int kK3InDistortion = 4;  // k3's index in OpenCV's distortion vector
  return {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2),
          dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3),
          dist.rows * dist.cols > kK3InDistortion ? dist.at<double>(kK3InDistortion) : 0.0};
}

// InputError when the board orientations of a camera's views (the angles between their board normals) span less
// than min_view_angle_deg: nearly identical views cannot separate focal length from distance.
void CheckViewSpread(const std::string& camera_name, const std::vector<UsedView>& used, double min_view_angle_deg) {
  double widest_deg = 0;
  for (size_t a = 0; a < used.size(); ++a) {
    for (size_t b = a + 1; b < used.size(); ++b) {
      const Eigen::Vector3d na = used[a].camera_from_board.linear().col(2);
      const Eigen::Vector3d nb = used[b].camera_from_board.linear().col(2);
      widest_deg = std::max(widest_deg, DegreesFromRadians(std::acos(std::clamp(na.dot(nb), -1.0, 1.0))));
    }
  }
  if (widest_deg < min_view_angle_deg) {
    throw InputError("calibration: camera '" + camera_name + "': the views are nearly the same (board " +
                     "orientations span " + std::to_string(widest_deg) + " deg, need at least " +
                     std::to_string(min_view_angle_deg) + "): tilt the board between views");
  }
}

// Step 1: for every camera, its usable views, initial intrinsics and each view's initial camera_from_board (into
// `rig`), and its name and views_without_target (into result->cameras).
void InitialiseCameras(const CalibrationInput& input, const CalibrationOptions& options, RigProblem* rig,
                       CalibrationResult* result, Progress* progress) {
  const int num_cameras = static_cast<int>(input.cameras.size());
  ProgressStart(progress, "initialise", num_cameras);
  rig->used.resize(num_cameras);
  rig->intrinsics.resize(num_cameras);
  result->cameras.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    const CalibrationCameraInput& camera = input.cameras[c];
    CameraCalibration& out = result->cameras[c];
    out.name = camera.name;
    OpenCvViews cv_views;
    std::vector<UsedView>& used = rig->used[c];
    used = SelectViews(camera, options, rig->board_points, &cv_views, &out);
    const OpenCvCalibration calibration = options.fix_intrinsics
                                              ? CalibrateWithKnownIntrinsics(camera, cv_views)
                                              : CalibrateFromSpreadViews(camera, cv_views, options.k3);
    rig->intrinsics[c] = ToIntrinsics(calibration);
    for (size_t v = 0; v < used.size(); ++v) {
      used[v].camera_from_board = FromRvecTvec(calibration.rvecs[v], calibration.tvecs[v]);
    }
    // Estimated intrinsics need some spread whatever --min-view-angle-deg says (13 copies of one image are one view).
    CheckViewSpread(camera.name, used,
                    options.fix_intrinsics ? options.min_view_angle_deg
                                           : std::max(options.min_view_angle_deg, kMinSpreadEstimatingIntrinsicsDeg));
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
}

// ---- 2. Camera poses relative to the reference camera, then one board pose per frame ----

// Every camera's camera_from_ref: breadth-first from the reference camera along the view graph, each new camera
// from the medoid of its transforms to an already placed camera over the frames both see. InputError for a
// camera not connected to the reference camera.
std::vector<Eigen::Isometry3d> ChainCameraPoses(const CalibrationInput& input, const RigProblem& rig) {
  const int num_cameras = rig.num_cameras();
  std::vector<std::optional<Eigen::Isometry3d>> camera_from_ref(num_cameras);
  camera_from_ref[rig.reference] = Eigen::Isometry3d::Identity();
  std::deque<int> queue = {rig.reference};
  while (!queue.empty()) {
    const int a = queue.front();
    queue.pop_front();
    for (int b = 0; b < num_cameras; ++b) {
      if (camera_from_ref[b]) continue;
      std::vector<Eigen::Isometry3d> b_from_a;
      for (const auto& [frame, va] : rig.view_of_frame[a]) {
        const auto it = rig.view_of_frame[b].find(frame);
        if (it == rig.view_of_frame[b].end()) continue;
        b_from_a.push_back(rig.used[b][it->second].camera_from_board * rig.used[a][va].camera_from_board.inverse());
      }
      if (b_from_a.empty()) continue;
      camera_from_ref[b] = Medoid(b_from_a) * *camera_from_ref[a];
      queue.push_back(b);
    }
  }
  std::vector<Eigen::Isometry3d> placed(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    if (!camera_from_ref[c]) {
      throw InputError("calibration: camera '" + input.cameras[c].name + "' is not connected to camera '" +
                       input.cameras[rig.reference].name +
                       "' through shared views (no frame in which both, or a chain of cameras, see the target)");
    }
    placed[c] = *camera_from_ref[c];
  }
  return placed;
}

// ref_from_board per frame, from the camera that sees the most target points in it (the first on a tie).
std::map<int64_t, Pose> InitialBoardPoses(const RigProblem& rig,
                                          const std::vector<Eigen::Isometry3d>& camera_from_ref) {
  std::map<int64_t, std::pair<size_t, Eigen::Isometry3d>> best;  // frame -> points, ref_from_board
  for (int c = 0; c < rig.num_cameras(); ++c) {
    for (const UsedView& view : rig.used[c]) {
      const size_t points = view.observation->point_ids.size();
      auto it = best.find(view.frame);
      if (it == best.end() || points > it->second.first) {
        best[view.frame] = {points, camera_from_ref[c].inverse() * view.camera_from_board};
      }
    }
  }
  std::map<int64_t, Pose> ref_from_board;
  for (const auto& [frame, entry] : best) ref_from_board[frame] = ToPose(entry.second);
  return ref_from_board;
}

// Step 2: the frame index of every camera's views, the initial camera_from_ref and ref_from_board, and every
// observation marked an inlier.
void InitialiseRigPoses(const CalibrationInput& input, RigProblem* rig) {
  const int num_cameras = rig->num_cameras();
  rig->view_of_frame.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    for (size_t v = 0; v < rig->used[c].size(); ++v) rig->view_of_frame[c][rig->used[c][v].frame] = v;
  }
  const std::vector<Eigen::Isometry3d> camera_from_ref = ChainCameraPoses(input, *rig);
  rig->ref_from_board = InitialBoardPoses(*rig, camera_from_ref);
  rig->camera_from_ref.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) rig->camera_from_ref[c] = ToPose(camera_from_ref[c]);
  rig->inlier.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    for (const UsedView& view : rig->used[c]) rig->inlier[c].emplace_back(view.observation->point_ids.size(), true);
  }
}

// ---- 3. The joint problem ----

// Builds a new Ceres problem over the inlier observations (Huber loss; intrinsics fixed or k3 held at its value
// as the options say; the reference camera's pose fixed) and solves it in place. Returns Ceres' iterations.
int BuildAndSolve(const CalibrationOptions& options, RigProblem* rig) {
  ceres::Problem::Options problem_options;
  rig->problem = std::make_unique<ceres::Problem>(problem_options);
  ceres::Problem& problem = *rig->problem;
  for (int c = 0; c < rig->num_cameras(); ++c) {
    for (size_t v = 0; v < rig->used[c].size(); ++v) {
      const UsedView& view = rig->used[c][v];
      for (size_t i = 0; i < view.observation->point_ids.size(); ++i) {
        if (!rig->inlier[c][v][i]) continue;
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, kResidualSize, kIntrinsicsSize, kPoseSize,
                                                     kPoseSize>(
            new ReprojectionError(rig->board_points[view.observation->point_ids[i]], view.observation->pixels[i]));
        problem.AddResidualBlock(cost, new ceres::HuberLoss(options.loss_scale_px), rig->intrinsics[c].data(),
                                 rig->camera_from_ref[c].data(), rig->ref_from_board[view.frame].data());
      }
    }
    if (options.fix_intrinsics) {
      problem.SetParameterBlockConstant(rig->intrinsics[c].data());
    } else if (!options.k3) {
      problem.SetManifold(rig->intrinsics[c].data(), new ceres::SubsetManifold(kIntrinsicsSize, {kK3Index}));
    }
  }
  problem.SetParameterBlockConstant(rig->camera_from_ref[rig->reference].data());
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = kFunctionTolerance;
  solver_options.parameter_tolerance = kParameterTolerance;
  solver_options.gradient_tolerance = kGradientTolerance;
  solver_options.num_threads = kSolverThreads;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  return static_cast<int>(summary.iterations.size());
}

// A camera's outlier threshold: median + outlier_mad_scale x 1.4826 x MAD of its reprojection error norms, at least
// outlier_threshold_px (so that clean data keeps every point and noisy data is not cut into its own distribution).
double OutlierThresholdPx(const CalibrationOptions& options, const RigProblem& rig, int c) {
  std::vector<double> errors;
  for (size_t v = 0; v < rig.used[c].size(); ++v) {
    for (size_t i = 0; i < rig.inlier[c][v].size(); ++i) errors.push_back(rig.ResidualPx(c, v, i).norm());
  }
  if (errors.empty() || options.outlier_mad_scale <= 0) return options.outlier_threshold_px;
  auto median = [](std::vector<double> values) {
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
  };
  const double centre = median(errors);
  std::vector<double> deviations;
  for (double e : errors) deviations.push_back(std::abs(e - centre));
  return std::max(options.outlier_threshold_px, centre + options.outlier_mad_scale * kMadToSigma * median(deviations));
}

// Marks every observation whose reprojection error exceeds its camera's outlier threshold as an outlier (the
// thresholds into `result`); returns how many.
int RejectOutliers(const CalibrationOptions& options, RigProblem* rig, CalibrationResult* result) {
  int removed = 0;
  for (int c = 0; c < rig->num_cameras(); ++c) {
    const double threshold_px = OutlierThresholdPx(options, *rig, c);
    result->cameras[c].outlier_threshold_px = threshold_px;
    for (size_t v = 0; v < rig->used[c].size(); ++v) {
      for (size_t i = 0; i < rig->inlier[c][v].size(); ++i) {
        if (rig->ResidualPx(c, v, i).norm() > threshold_px) {
          rig->inlier[c][v][i] = false;
          ++removed;
        }
      }
    }
  }
  return removed;
}

// Step 3: the joint solve, outlier rejection and, if any were removed, a final solve without them. Records the
// initial RMS and the iterations in `result`; starts the "solve" progress phase (the covariance ends it).
void SolveJointly(const CalibrationOptions& options, RigProblem* rig, CalibrationResult* result,
                  Progress* progress) {
  result->initial_rms_px = rig->RmsPx();
  ProgressStart(progress, "solve", kSolveSteps);
  result->iterations += BuildAndSolve(options, rig);
  ProgressAdvance(progress);
  if (RejectOutliers(options, rig, result) > 0) result->iterations += BuildAndSolve(options, rig);
  ProgressAdvance(progress);
}

// ---- 4. Covariance ----

// Ceres' covariance of `blocks` in `problem`: sparse QR (fast; needs a full-rank Jacobian, which the fixed
// reference camera gives), Eigen's rather than SuiteSparse's: SuiteSparse's goes through the system BLAS, whose last
// bits were seen to differ between two runs of the same calibration on the CI machine; if the data leave a direction undetermined, the dense SVD pseudo-inverse, which gives
// that parameter a large std instead of failing. *ok says whether either succeeded (true for no blocks).
std::unique_ptr<ceres::Covariance> ComputeCovariance(
    const std::vector<std::pair<const double*, const double*>>& blocks, ceres::Problem* problem, bool* ok) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  covariance_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  auto covariance = std::make_unique<ceres::Covariance>(covariance_options);
  *ok = blocks.empty() || covariance->Compute(blocks, problem);
  if (!*ok) {
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;
    covariance = std::make_unique<ceres::Covariance>(covariance_options);
    *ok = covariance->Compute(blocks, problem);
  }
  return covariance;
}

// A non-reference camera's pose std from the covariance of its camera_from_ref block: the angle-axis std ~ the
// rotation std (small angles); the camera position in the reference frame is -R^T t, whose std we take from t's
// (rotation uncertainty adds |t| * angle std; included). Both rotated into the reference frame.
void SetPoseStd(const ceres::Covariance& covariance, double sigma2, const Pose& camera_from_ref,
                CameraCalibration* out) {
  std::array<double, kPoseSize * kPoseSize> pose_covariance;
  covariance.GetCovarianceBlock(camera_from_ref.data(), camera_from_ref.data(), pose_covariance.data());
  Eigen::Matrix<double, kPoseSize, kPoseSize, Eigen::RowMajor> cov(pose_covariance.data());
  cov *= sigma2;
  const Eigen::Isometry3d ref_from_camera = FromPose(camera_from_ref).inverse();
  const Eigen::Matrix3d r = ref_from_camera.linear();
  const Eigen::Matrix3d rotation_cov = r * cov.topLeftCorner<3, 3>() * r.transpose();
  const Eigen::Matrix3d translation_cov = r * cov.bottomRightCorner<3, 3>() * r.transpose();
  for (int i = 0; i < 3; ++i) {
    out->rotation_std_deg[i] = RoundStd(DegreesFromRadians(std::sqrt(std::max(0.0, rotation_cov(i, i)))));
    out->position_std_m[i] = RoundStd(std::sqrt(std::max(0.0, translation_cov(i, i))));
  }
}

// Step 4: standard deviations of every estimated intrinsic and camera pose (in the reference camera's gauge),
// from Ceres' covariance of the last solve scaled by the residual variance (from rms_px).
void EstimateStandardDeviations(const CalibrationOptions& options, double rms_px, RigProblem* rig,
                                CalibrationResult* result) {
  const int num_cameras = rig->num_cameras();
  int64_t num_residuals = 0;
  for (int c = 0; c < num_cameras; ++c) {
    for (const auto& view_inliers : rig->inlier[c]) {
      num_residuals += kResidualSize * std::count(view_inliers.begin(), view_inliers.end(), true);
    }
  }
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int c = 0; c < num_cameras; ++c) {
    if (!options.fix_intrinsics) blocks.emplace_back(rig->intrinsics[c].data(), rig->intrinsics[c].data());
    if (c != rig->reference) blocks.emplace_back(rig->camera_from_ref[c].data(), rig->camera_from_ref[c].data());
  }
  const std::unique_ptr<ceres::Covariance> covariance =
      ComputeCovariance(blocks, rig->problem.get(), &result->covariance_ok);
  if (!result->covariance_ok) return;
  const int64_t num_parameters = rig->problem->NumParameters();
  const double sigma2 =
      num_residuals > num_parameters ? rms_px * rms_px * num_residuals / (num_residuals - num_parameters) : 0;
  for (int c = 0; c < num_cameras; ++c) {
    CameraCalibration& out = result->cameras[c];
    if (!options.fix_intrinsics) {
      std::array<double, kIntrinsicsSize * kIntrinsicsSize> intrinsics_covariance;
      covariance->GetCovarianceBlock(rig->intrinsics[c].data(), rig->intrinsics[c].data(),
                                     intrinsics_covariance.data());
      for (int i = 0; i < kIntrinsicsSize; ++i) {
        out.intrinsics_std[i] =
            RoundStd(std::sqrt(std::max(0.0, sigma2 * intrinsics_covariance[kIntrinsicsSize * i + i])));
      }
      if (!options.k3) out.intrinsics_std[kK3Index] = 0;
    }
    if (c != rig->reference) SetPoseStd(*covariance, sigma2, rig->camera_from_ref[c], &out);
  }
}

// ---- 5. The world frame ----

// Step 5: world_from_ref for options.world: identity for kCamera and kTag, the inverse board pose at
// options.world_frame (default the frame seen by the most cameras, the first on a tie) for kBoard, the given pose
// for kGiven.
// InputError for a world_frame in which no camera sees the target.
Eigen::Isometry3d WorldFromReference(const CalibrationOptions& options, const RigProblem& rig) {
  if (options.world == WorldFrame::kGiven) return options.world_from_camera_given;  // the reference is world_camera
  if (options.world != WorldFrame::kBoard) return Eigen::Isometry3d::Identity();
  int64_t frame = options.world_frame;
  if (frame < 0) {
    int best = -1;
    for (const auto& [f, pose] : rig.ref_from_board) {
      int seen = 0;
      for (int c = 0; c < rig.num_cameras(); ++c) seen += rig.view_of_frame[c].count(f) ? 1 : 0;
      if (seen > best) {
        best = seen;
        frame = f;
      }
    }
  }
  const auto it = rig.ref_from_board.find(frame);
  if (it == rig.ref_from_board.end()) {
    throw InputError("CalibrationOptions.world_frame = " + std::to_string(frame) +
                     " (no camera sees the target in that frame)");
  }
  return FromPose(it->second).inverse();
}

// ---- 6. Results ----

// An intrinsics block as CameraIntrinsics of an image size (OpenCV's distortion model).
CameraIntrinsics ToCameraIntrinsics(const Intrinsics& k, int width, int height) {
  CameraIntrinsics intrinsics;
  intrinsics.width = width;
  intrinsics.height = height;
  intrinsics.fx = k[0];
  intrinsics.fy = k[1];
  intrinsics.cx = k[2];
  intrinsics.cy = k[3];
  intrinsics.distortion_model = DistortionModel::kOpenCv;
  intrinsics.distortion = {k[4], k[5], k[6], k[7], k[8]};
  return intrinsics;
}

// The residuals of view v of camera c; adds its outliers to out->outliers and returns the sum of its inliers'
// squared errors (pixels squared) and their number in *sum_px2 and *inliers.
ViewResidual ResidualsOfView(const RigProblem& rig, int c, size_t v, double* sum_px2, int* inliers,
                             CameraCalibration* out) {
  const UsedView& view = rig.used[c][v];
  ViewResidual residual;
  residual.frame = view.frame;
  double view_sum = 0;
  int view_n = 0;
  for (size_t i = 0; i < view.observation->point_ids.size(); ++i) {
    const Eigen::Vector2d r = rig.ResidualPx(c, v, i);
    residual.point_ids.push_back(view.observation->point_ids[i]);
    residual.detected_px.push_back(view.observation->pixels[i]);
    residual.reprojected_px.push_back(view.observation->pixels[i] + r);
    residual.inlier.push_back(rig.inlier[c][v][i]);
    if (rig.inlier[c][v][i]) {
      view_sum += r.squaredNorm();
      ++view_n;
    } else {
      ++out->outliers;
    }
  }
  residual.rms_px = view_n > 0 ? std::sqrt(view_sum / view_n) : 0;
  *sum_px2 = view_sum;
  *inliers = view_n;
  return residual;
}

// Step 6: every camera's intrinsics, world_from_camera, residuals and counts, the rig, and world_from_board per
// frame, from the solved problem and world_from_ref.
void FillResults(const CalibrationInput& input, const RigProblem& rig, const Eigen::Isometry3d& world_from_ref,
                 CalibrationResult* result) {
  for (int c = 0; c < rig.num_cameras(); ++c) {
    CameraCalibration& out = result->cameras[c];
    const CalibrationCameraInput& camera = input.cameras[c];
    out.intrinsics = ToCameraIntrinsics(rig.intrinsics[c], camera.width, camera.height);
    out.world_from_camera = world_from_ref * FromPose(rig.camera_from_ref[c]).inverse();
    out.views_used = static_cast<int>(rig.used[c].size());
    double sum = 0;
    for (size_t v = 0; v < rig.used[c].size(); ++v) {
      double view_sum = 0;
      int view_n = 0;
      out.views.push_back(ResidualsOfView(rig, c, v, &view_sum, &view_n, &out));
      sum += view_sum;
      out.observations += view_n;
    }
    out.rms_px = out.observations > 0 ? std::sqrt(sum / out.observations) : 0;
    RigCamera rig_camera;
    rig_camera.name = out.name;
    rig_camera.intrinsics = out.intrinsics;
    rig_camera.static_world_from_camera = out.world_from_camera;
    result->rig.cameras.push_back(rig_camera);
  }
  for (const auto& [frame, pose] : rig.ref_from_board) {
    result->world_from_board[frame] = world_from_ref * FromPose(pose);
  }
}

}  // namespace

CalibrationResult RunCalibration(const CalibrationInput& input, const CalibrationOptions& options,
                                 Progress* progress) {
  options.Check();
  RigProblem rig;
  rig.board_points = input.target.Points();
  if (input.cameras.empty()) throw InputError("calibration: expected at least one camera, found none");
  rig.reference = ReferenceCamera(input, options);
  CalibrationResult result;
  InitialiseCameras(input, options, &rig, &result, progress);  // 1. per camera
  InitialiseRigPoses(input, &rig);                             // 2. camera and board poses
  SolveJointly(options, &rig, &result, progress);              // 3. the joint problem
  const double rms_px = rig.RmsPx();
  if (options.compute_covariance) EstimateStandardDeviations(options, rms_px, &rig, &result);  // 4. covariance
  ProgressAdvance(progress);
  ProgressFinish(progress);
  const Eigen::Isometry3d world_from_ref = WorldFromReference(options, rig);  // 5. the world frame
  result.rms_px = rms_px;
  FillResults(input, rig, world_from_ref, &result);  // 6. results
  return result;
}

void ChangeWorldFrame(const Eigen::Isometry3d& new_world_from_world, CalibrationResult* result) {
  P4D_CHECK(result->rig.cameras.size() == result->cameras.size(), "one rig camera per calibrated camera");
  for (size_t c = 0; c < result->cameras.size(); ++c) {
    result->cameras[c].world_from_camera = new_world_from_world * result->cameras[c].world_from_camera;
    result->rig.cameras[c].static_world_from_camera = result->cameras[c].world_from_camera;
  }
  for (auto& [frame, pose] : result->world_from_board) pose = new_world_from_world * pose;
}

std::vector<double> CalibrateEachCameraWithOpenCv(const CalibrationInput& input, int min_points_per_view) {
  const std::vector<Eigen::Vector3d> board_points = input.target.Points();
  std::vector<double> rms;
  for (const CalibrationCameraInput& camera : input.cameras) {
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    for (const CalibrationView& view : camera.views) {
      if (static_cast<int>(view.observation.point_ids.size()) < min_points_per_view) continue;
      AppendOpenCvView(board_points, view.observation, &object_points, &image_points);
    }
    cv::Mat k, dist;
    std::vector<cv::Mat> rvecs, tvecs;
    rms.push_back(object_points.size() < 3 ? 0.0
                                           : cv::calibrateCamera(object_points, image_points,
                                                                 cv::Size(camera.width, camera.height), k, dist,
                                                                 rvecs, tvecs, 0));
  }
  return rms;
}

Eigen::Isometry3d LocateWorldTag(const std::vector<CameraCalibration>& cameras,
                                 const std::vector<std::vector<std::array<Eigen::Vector2d, 4>>>& corners_per_view,
                                 double tag_size_m) {
  P4D_CHECK(cameras.size() == corners_per_view.size(), "one corner list per camera");
  // libapriltag's p[0..3]: bottom-left, bottom-right, top-right, top-left as printed; in the tag frame (x right,
  // y up, z out of the tag) those are (-h, -h), (h, -h), (h, h), (-h, h). IPPE_SQUARE wants exactly this order
  // of a square centred at the origin in the z = 0 plane (top-left, top-right, bottom-right, bottom-left with
  // its own y down), so the points are given explicitly instead.
  const float h = static_cast<float>(tag_size_m / 2);
  const std::vector<cv::Point3f> object = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  std::vector<Eigen::Isometry3d> world_from_tag;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const CameraIntrinsics& k = cameras[c].intrinsics;
    const cv::Mat matrix = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    const cv::Mat dist = (cv::Mat_<double>(kDistortionSize, 1) << k.distortion[0], k.distortion[1], k.distortion[2],
                          k.distortion[3], k.distortion[4]);
    for (const auto& corners : corners_per_view[c]) {
      std::vector<cv::Point2f> image;
      for (const Eigen::Vector2d& p : corners) image.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      cv::Mat rvec, tvec;
      if (!cv::solvePnP(object, image, matrix, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) continue;
      world_from_tag.push_back(cameras[c].world_from_camera * FromRvecTvec(rvec, tvec));
    }
  }
  if (world_from_tag.empty()) throw InputError("calibration: the world tag was not seen by any camera");
  return Medoid(world_from_tag);
}

}  // namespace p4d
