#include "calib/calibrate.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"

namespace p4d {

void CalibrationOptions::Check() const {
  CheckOption(min_views >= 1, "CalibrationOptions", "min_views", min_views, "must be >= 1");
  CheckOption(fix_intrinsics || min_views >= 3, "CalibrationOptions", "min_views", min_views,
              "must be >= 3 when intrinsics are estimated");
  CheckOption(min_points_per_view >= 4, "CalibrationOptions", "min_points_per_view", min_points_per_view,
              "must be >= 4");
  CheckOption(min_view_angle_deg >= 0, "CalibrationOptions", "min_view_angle_deg", min_view_angle_deg,
              "must be >= 0");
  CheckOption(loss_scale_px > 0, "CalibrationOptions", "loss_scale_px", loss_scale_px, "must be > 0");
  CheckOption(outlier_threshold_px > 0, "CalibrationOptions", "outlier_threshold_px", outlier_threshold_px,
              "must be > 0");
  CheckOption(max_iterations >= 1, "CalibrationOptions", "max_iterations", max_iterations, "must be >= 1");
  CheckOption(world == "camera" || world == "board" || world == "given", "CalibrationOptions", "world", world,
              "must be camera, board or given");
}

namespace {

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

using Pose = std::array<double, 6>;  // angle-axis, translation: target_from_source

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

}  // namespace

CalibrationResult RunCalibration(const CalibrationInput& input, const CalibrationOptions& options,
                                 Progress* progress) {
  options.Check();
  const CalibrationTarget& target = input.target;
  const std::vector<Eigen::Vector3d> board_points = target.Points();
  const int num_cameras = static_cast<int>(input.cameras.size());
  if (num_cameras == 0) throw InputError("calibration: expected at least one camera, found none");

  int reference = 0;
  if (!options.world_camera.empty()) {
    reference = -1;
    for (int c = 0; c < num_cameras; ++c) {
      if (input.cameras[c].name == options.world_camera) reference = c;
    }
    if (reference < 0) {
      throw InputError("CalibrationOptions.world_camera = " + options.world_camera + " (not a camera of the input)");
    }
  }

  // 1. Per camera: usable views and an initial calibration.
  ProgressStart(progress, "initialise", num_cameras);
  std::vector<std::vector<UsedView>> used(num_cameras);
  std::vector<std::array<double, 9>> intrinsics(num_cameras);
  CalibrationResult result;
  result.cameras.resize(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    const CalibrationCameraInput& camera = input.cameras[c];
    CameraCalibration& out = result.cameras[c];
    out.name = camera.name;
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    for (const CalibrationView& view : camera.views) {
      if (static_cast<int>(view.observation.point_ids.size()) < options.min_points_per_view) {
        ++out.views_without_target;
        continue;
      }
      AppendOpenCvView(board_points, view.observation, &object_points, &image_points);
      used[c].push_back({view.frame, &view.observation, Eigen::Isometry3d::Identity()});
    }
    if (used[c].empty()) {
      throw InputError("calibration: camera '" + camera.name + "' never sees the target (" +
                       std::to_string(camera.views.size()) + " images, none with at least " +
                       std::to_string(options.min_points_per_view) + " target points)");
    }
    if (static_cast<int>(used[c].size()) < options.min_views) {
      throw InputError("calibration: camera '" + camera.name + "': expected at least " +
                       std::to_string(options.min_views) + " views with the target, found " +
                       std::to_string(used[c].size()));
    }
    cv::Mat k = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
    std::vector<cv::Mat> rvecs, tvecs;
    if (options.fix_intrinsics) {
      if (!camera.known_intrinsics) {
        throw InputError("calibration: camera '" + camera.name + "': fixed intrinsics requested but none given");
      }
      const CameraIntrinsics& known = *camera.known_intrinsics;
      k.at<double>(0, 0) = known.fx;
      k.at<double>(1, 1) = known.fy;
      k.at<double>(0, 2) = known.cx;
      k.at<double>(1, 2) = known.cy;
      for (int i = 0; i < 5; ++i) {
        dist.at<double>(i) = known.distortion_model == DistortionModel::kOpenCv ? known.distortion[i] : 0.0;
      }
      for (size_t v = 0; v < object_points.size(); ++v) {
        cv::Mat rvec, tvec;
        cv::solvePnP(object_points[v], image_points[v], k, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
        rvecs.push_back(rvec);
        tvecs.push_back(tvec);
      }
    } else {
      // calibrateCamera's dense solve grows with the cube of the number of views: initialise the intrinsics from at
      // most 20 views spread over the sequence, then the other views' board poses with solvePnP.
      const int flags = options.estimate_k3 ? 0 : cv::CALIB_FIX_K3;
      constexpr size_t kInitViews = 20;
      std::vector<size_t> subset;
      for (size_t i = 0; i < std::min(kInitViews, object_points.size()); ++i) {
        subset.push_back(i * object_points.size() / std::min(kInitViews, object_points.size()));
      }
      std::vector<std::vector<cv::Point3f>> subset_object;
      std::vector<std::vector<cv::Point2f>> subset_image;
      for (size_t i : subset) {
        subset_object.push_back(object_points[i]);
        subset_image.push_back(image_points[i]);
      }
      std::vector<cv::Mat> subset_rvecs, subset_tvecs;
      cv::calibrateCamera(subset_object, subset_image, cv::Size(camera.width, camera.height), k, dist, subset_rvecs,
                          subset_tvecs, flags);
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
    }
    intrinsics[c] = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2),
                     dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3),
                     dist.rows * dist.cols > 4 ? dist.at<double>(4) : 0.0};
    double widest = 0;
    for (size_t v = 0; v < used[c].size(); ++v) {
      used[c][v].camera_from_board = FromRvecTvec(rvecs[v], tvecs[v]);
    }
    for (size_t a = 0; a < used[c].size(); ++a) {
      for (size_t b = a + 1; b < used[c].size(); ++b) {
        const Eigen::Vector3d na = used[c][a].camera_from_board.linear().col(2);
        const Eigen::Vector3d nb = used[c][b].camera_from_board.linear().col(2);
        widest = std::max(widest, std::acos(std::clamp(na.dot(nb), -1.0, 1.0)) * 180 / M_PI);
      }
    }
    if (widest < options.min_view_angle_deg) {
      throw InputError("calibration: camera '" + camera.name + "': the views are nearly the same (board " +
                       "orientations span " + std::to_string(widest) + " deg, need at least " +
                       std::to_string(options.min_view_angle_deg) + "): tilt the board between views");
    }
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);

  // 2. Camera poses relative to the reference camera along the view graph, then one board pose per frame.
  std::vector<std::map<int64_t, size_t>> view_of_frame(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    for (size_t v = 0; v < used[c].size(); ++v) view_of_frame[c][used[c][v].frame] = v;
  }
  std::vector<std::optional<Eigen::Isometry3d>> camera_from_ref(num_cameras);
  camera_from_ref[reference] = Eigen::Isometry3d::Identity();
  std::deque<int> queue = {reference};
  while (!queue.empty()) {
    const int a = queue.front();
    queue.pop_front();
    for (int b = 0; b < num_cameras; ++b) {
      if (camera_from_ref[b]) continue;
      std::vector<Eigen::Isometry3d> b_from_a;
      for (const auto& [frame, va] : view_of_frame[a]) {
        const auto it = view_of_frame[b].find(frame);
        if (it == view_of_frame[b].end()) continue;
        b_from_a.push_back(used[b][it->second].camera_from_board * used[a][va].camera_from_board.inverse());
      }
      if (b_from_a.empty()) continue;
      camera_from_ref[b] = Medoid(b_from_a) * *camera_from_ref[a];
      queue.push_back(b);
    }
  }
  for (int c = 0; c < num_cameras; ++c) {
    if (!camera_from_ref[c]) {
      throw InputError("calibration: camera '" + input.cameras[c].name + "' is not connected to camera '" +
                       input.cameras[reference].name +
                       "' through shared views (no frame in which both, or a chain of cameras, see the target)");
    }
  }
  std::map<int64_t, Pose> ref_from_board;
  {
    std::map<int64_t, std::pair<size_t, Eigen::Isometry3d>> best;  // most points wins
    for (int c = 0; c < num_cameras; ++c) {
      for (const UsedView& view : used[c]) {
        const size_t points = view.observation->point_ids.size();
        auto it = best.find(view.frame);
        if (it == best.end() || points > it->second.first) {
          best[view.frame] = {points, camera_from_ref[c]->inverse() * view.camera_from_board};
        }
      }
    }
    for (const auto& [frame, entry] : best) ref_from_board[frame] = ToPose(entry.second);
  }

  // 3. The joint problem.
  std::vector<Pose> camera_poses(num_cameras);
  for (int c = 0; c < num_cameras; ++c) camera_poses[c] = ToPose(*camera_from_ref[c]);
  // inlier[c][v][i]
  std::vector<std::vector<std::vector<bool>>> inlier(num_cameras);
  for (int c = 0; c < num_cameras; ++c) {
    for (const UsedView& view : used[c]) inlier[c].emplace_back(view.observation->point_ids.size(), true);
  }
  auto residual_of = [&](int c, size_t v, size_t i) {
    const UsedView& view = used[c][v];
    const ReprojectionError error(board_points[view.observation->point_ids[i]], view.observation->pixels[i]);
    double r[2];
    error(intrinsics[c].data(), camera_poses[c].data(), ref_from_board[view.frame].data(), r);
    return Eigen::Vector2d(r[0], r[1]);
  };
  auto rms = [&]() {
    double sum = 0;
    int64_t n = 0;
    for (int c = 0; c < num_cameras; ++c) {
      for (size_t v = 0; v < used[c].size(); ++v) {
        for (size_t i = 0; i < inlier[c][v].size(); ++i) {
          if (!inlier[c][v][i]) continue;
          sum += residual_of(c, v, i).squaredNorm();
          ++n;
        }
      }
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  };
  result.initial_rms_px = rms();

  ceres::Problem::Options problem_options;
  std::unique_ptr<ceres::Problem> problem;
  auto build_and_solve = [&]() {
    problem = std::make_unique<ceres::Problem>(problem_options);
    for (int c = 0; c < num_cameras; ++c) {
      for (size_t v = 0; v < used[c].size(); ++v) {
        const UsedView& view = used[c][v];
        for (size_t i = 0; i < view.observation->point_ids.size(); ++i) {
          if (!inlier[c][v][i]) continue;
          auto* cost = new ceres::AutoDiffCostFunction<ReprojectionError, 2, 9, 6, 6>(
              new ReprojectionError(board_points[view.observation->point_ids[i]], view.observation->pixels[i]));
          problem->AddResidualBlock(cost, new ceres::HuberLoss(options.loss_scale_px), intrinsics[c].data(),
                                    camera_poses[c].data(), ref_from_board[view.frame].data());
        }
      }
      if (options.fix_intrinsics) {
        problem->SetParameterBlockConstant(intrinsics[c].data());
      } else if (!options.estimate_k3) {
        problem->SetManifold(intrinsics[c].data(), new ceres::SubsetManifold(9, {8}));
      }
    }
    problem->SetParameterBlockConstant(camera_poses[reference].data());
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_SCHUR;
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.function_tolerance = 1e-12;
    solver_options.parameter_tolerance = 1e-12;
    solver_options.gradient_tolerance = 1e-14;
    solver_options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, problem.get(), &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
  };
  ProgressStart(progress, "solve", 3);
  build_and_solve();
  ProgressAdvance(progress);
  // Outlier rejection and a final solve without them.
  int removed = 0;
  for (int c = 0; c < num_cameras; ++c) {
    for (size_t v = 0; v < used[c].size(); ++v) {
      for (size_t i = 0; i < inlier[c][v].size(); ++i) {
        if (residual_of(c, v, i).norm() > options.outlier_threshold_px) {
          inlier[c][v][i] = false;
          ++removed;
        }
      }
    }
  }
  if (removed > 0) build_and_solve();
  ProgressAdvance(progress);

  // 4. Covariance (in the reference camera's gauge), scaled by the residual variance.
  std::vector<std::array<double, 81>> intrinsics_covariance(num_cameras);
  std::vector<std::array<double, 36>> pose_covariance(num_cameras);
  int64_t num_residuals = 0;
  for (int c = 0; c < num_cameras; ++c) {
    for (const auto& view_inliers : inlier[c]) num_residuals += 2 * std::count(view_inliers.begin(), view_inliers.end(), true);
  }
  const double final_rms = rms();
  if (options.compute_covariance) {
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int c = 0; c < num_cameras; ++c) {
      if (!options.fix_intrinsics) blocks.emplace_back(intrinsics[c].data(), intrinsics[c].data());
      if (c != reference) blocks.emplace_back(camera_poses[c].data(), camera_poses[c].data());
    }
    // Sparse QR (fast; needs a full-rank Jacobian, which the fixed reference camera gives); if the data leave a
    // direction undetermined, the dense SVD pseudo-inverse gives that parameter a large std instead of failing.
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::SPARSE_QR;
    auto covariance = std::make_unique<ceres::Covariance>(covariance_options);
    result.covariance_ok = blocks.empty() || covariance->Compute(blocks, problem.get());
    if (!result.covariance_ok) {
      covariance_options.algorithm_type = ceres::DENSE_SVD;
      covariance_options.null_space_rank = -1;
      covariance = std::make_unique<ceres::Covariance>(covariance_options);
      result.covariance_ok = covariance->Compute(blocks, problem.get());
    }
    if (result.covariance_ok) {
      const int64_t num_parameters = problem->NumParameters();
      const double sigma2 =
          num_residuals > num_parameters ? final_rms * final_rms * num_residuals / (num_residuals - num_parameters) : 0;
      for (int c = 0; c < num_cameras; ++c) {
        if (!options.fix_intrinsics) {
          covariance->GetCovarianceBlock(intrinsics[c].data(), intrinsics[c].data(), intrinsics_covariance[c].data());
          for (int i = 0; i < 9; ++i) {
            result.cameras[c].intrinsics_std[i] = std::sqrt(std::max(0.0, sigma2 * intrinsics_covariance[c][9 * i + i]));
          }
          if (!options.estimate_k3) result.cameras[c].intrinsics_std[8] = 0;
        }
        if (c != reference) {
          covariance->GetCovarianceBlock(camera_poses[c].data(), camera_poses[c].data(), pose_covariance[c].data());
          // camera_from_ref: angle-axis std ~ rotation std (small angles); the camera position in the reference
          // frame is -R^T t, whose std we take from t's (rotation uncertainty adds |t| * angle std; included).
          Eigen::Matrix<double, 6, 6, Eigen::RowMajor> cov(pose_covariance[c].data());
          cov *= sigma2;
          const Eigen::Isometry3d ref_from_camera = FromPose(camera_poses[c]).inverse();
          const Eigen::Matrix3d r = ref_from_camera.linear();
          const Eigen::Matrix3d rotation_cov = r * cov.topLeftCorner<3, 3>() * r.transpose();
          const Eigen::Matrix3d translation_cov = r * cov.bottomRightCorner<3, 3>() * r.transpose();
          for (int i = 0; i < 3; ++i) {
            result.cameras[c].rotation_std_deg[i] = std::sqrt(std::max(0.0, rotation_cov(i, i))) * 180 / M_PI;
            result.cameras[c].position_std_m[i] = std::sqrt(std::max(0.0, translation_cov(i, i)));
          }
        }
      }
    }
  }
  ProgressAdvance(progress);
  ProgressFinish(progress);

  // 5. The world frame.
  Eigen::Isometry3d world_from_ref = Eigen::Isometry3d::Identity();
  if (options.world == "board") {
    int64_t frame = options.world_frame;
    if (frame < 0) {
      int best = -1;
      for (const auto& [f, pose] : ref_from_board) {
        int seen = 0;
        for (int c = 0; c < num_cameras; ++c) seen += view_of_frame[c].count(f) ? 1 : 0;
        if (seen > best) {
          best = seen;
          frame = f;
        }
      }
    }
    const auto it = ref_from_board.find(frame);
    if (it == ref_from_board.end()) {
      throw InputError("CalibrationOptions.world_frame = " + std::to_string(frame) +
                       " (no camera sees the target in that frame)");
    }
    world_from_ref = FromPose(it->second).inverse();
  } else if (options.world == "given") {
    world_from_ref = options.world_from_camera_given;  // the reference camera is world_camera
  }

  // 6. Results.
  result.rms_px = final_rms;
  for (int c = 0; c < num_cameras; ++c) {
    CameraCalibration& out = result.cameras[c];
    const CalibrationCameraInput& camera = input.cameras[c];
    out.intrinsics.width = camera.width;
    out.intrinsics.height = camera.height;
    out.intrinsics.fx = intrinsics[c][0];
    out.intrinsics.fy = intrinsics[c][1];
    out.intrinsics.cx = intrinsics[c][2];
    out.intrinsics.cy = intrinsics[c][3];
    out.intrinsics.distortion_model = DistortionModel::kOpenCv;
    out.intrinsics.distortion = {intrinsics[c][4], intrinsics[c][5], intrinsics[c][6], intrinsics[c][7],
                                 intrinsics[c][8]};
    out.world_from_camera = world_from_ref * FromPose(camera_poses[c]).inverse();
    out.views_used = static_cast<int>(used[c].size());
    double sum = 0;
    for (size_t v = 0; v < used[c].size(); ++v) {
      const UsedView& view = used[c][v];
      ViewResidual residual;
      residual.frame = view.frame;
      double view_sum = 0;
      int view_n = 0;
      for (size_t i = 0; i < view.observation->point_ids.size(); ++i) {
        const Eigen::Vector2d r = residual_of(c, static_cast<int>(v), i);
        residual.point_ids.push_back(view.observation->point_ids[i]);
        residual.detected_px.push_back(view.observation->pixels[i]);
        residual.reprojected_px.push_back(view.observation->pixels[i] + r);
        residual.inlier.push_back(inlier[c][v][i]);
        if (inlier[c][v][i]) {
          view_sum += r.squaredNorm();
          ++view_n;
        } else {
          ++out.outliers;
        }
      }
      residual.rms_px = view_n > 0 ? std::sqrt(view_sum / view_n) : 0;
      sum += view_sum;
      out.observations += view_n;
      out.views.push_back(residual);
    }
    out.rms_px = out.observations > 0 ? std::sqrt(sum / out.observations) : 0;
    RigCamera rig_camera;
    rig_camera.name = out.name;
    rig_camera.intrinsics = out.intrinsics;
    rig_camera.static_world_from_camera = out.world_from_camera;
    result.rig.cameras.push_back(rig_camera);
  }
  for (const auto& [frame, pose] : ref_from_board) result.world_from_board[frame] = world_from_ref * FromPose(pose);
  return result;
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
    const cv::Mat dist = (cv::Mat_<double>(5, 1) << k.distortion[0], k.distortion[1], k.distortion[2],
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
