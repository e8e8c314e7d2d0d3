#include "tracks/tracker/point_filter.h"

#include <Eigen/Cholesky>

namespace p4d::tracker {
namespace {

using Mat3 = Eigen::Matrix3d;

// Chi-square quantile of 3 degrees of freedom at 99.9 %: an observation farther than this (squared Mahalanobis
// distance) from the prediction is another motion, not noise.
constexpr double kGateChiSquare = 16.27;
// Velocity uncertainty (metres/frame) at the start and after a restart: a point may be moving already.
constexpr double kStartVelocitySigma_m = 0.01;

Mat3 ObservationCovariance(const PointObservation& o) {
  const Vec3 ray = o.ray.normalized();
  const Mat3 along = ray * ray.transpose();
  return o.sigma_along_m * o.sigma_along_m * along + o.sigma_across_m * o.sigma_across_m * (Mat3::Identity() - along);
}

}  // namespace

PointFilter::PointFilter(const Vec3& start) {
  state_.head<3>() = start;
  covariance_.bottomRightCorner<3, 3>() = kStartVelocitySigma_m * kStartVelocitySigma_m * Mat3::Identity();
}

void PointFilter::Predict(const PointFilterNoise& noise) {
  Eigen::Matrix<double, 6, 6> f = Eigen::Matrix<double, 6, 6>::Identity();
  f.topRightCorner<3, 3>() = Mat3::Identity();
  state_ = f * state_;
  // White acceleration: a velocity change of sigma a per frame, its effect on the position half of it.
  const double a2 = noise.acceleration_m * noise.acceleration_m;
  Eigen::Matrix<double, 6, 6> q;
  q << 0.25 * a2 * Mat3::Identity(), 0.5 * a2 * Mat3::Identity(), 0.5 * a2 * Mat3::Identity(), a2 * Mat3::Identity();
  covariance_ = f * covariance_ * f.transpose() + q;
}

bool PointFilter::Update(const PointObservation& observation) {
  const Mat3 r = ObservationCovariance(observation);
  const Mat3 s = covariance_.topLeftCorner<3, 3>() + r;
  const Vec3 innovation = observation.world - position();
  const Eigen::LDLT<Mat3> s_ldlt(s);
  if (s_ldlt.info() != Eigen::Success || innovation.dot(s_ldlt.solve(innovation)) > kGateChiSquare) {
    state_.head<3>() = observation.world;
    state_.tail<3>().setZero();
    covariance_.setZero();
    covariance_.topLeftCorner<3, 3>() = r;
    covariance_.bottomRightCorner<3, 3>() = kStartVelocitySigma_m * kStartVelocitySigma_m * Mat3::Identity();
    return false;
  }
  // Kalman gain K = P H^T S^-1 with H = [I 0].
  const Eigen::Matrix<double, 6, 3> gain = s_ldlt.solve(covariance_.leftCols<3>().transpose()).transpose();
  state_ += gain * innovation;
  Eigen::Matrix<double, 6, 6> i_kh = Eigen::Matrix<double, 6, 6>::Identity();
  i_kh.leftCols<3>() -= gain;
  covariance_ = i_kh * covariance_;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose()).eval();
  return true;
}

void PointFilter::Reset(const Vec3& position, const Vec3& velocity) {
  state_.head<3>() = position;
  state_.tail<3>() = velocity;
}

}  // namespace p4d::tracker
