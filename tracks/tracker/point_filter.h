// Internal to the tracker: the world position of a point tracked alone, filtered over its noisy per-frame lifts.
// Each frame's observation (flow result lifted with depth and the camera's pose) is off by the depth noise along
// the camera's ray (4 cm at 4 m on a Kinect) and by the flow's and the poses' error across it; re-lifting every frame
// turns that noise into the track. A constant-velocity Kalman filter per point averages it away while the point
// moves as before, and restarts from the observation when the point visibly starts another motion (the observation
// is outside the filter's 99.9 % ellipsoid). Nothing assumes the scene is static: a still point is one whose
// velocity the filter finds to be zero.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "tracks/tracker/view.h"

namespace p4d::tracker {

struct PointFilterNoise {
  double acceleration_m = 0.002;  // process noise: std. dev. of a point's velocity change per frame, metres/frame
};

// An observation's noise: sigma_along_m along the unit ray `ray` (the depth), sigma_across_m across it.
struct PointObservation {
  Vec3 world = Vec3::Zero();
  Vec3 ray = Vec3::UnitZ();
  double sigma_along_m = 0;
  double sigma_across_m = 0;
};

class PointFilter {
 public:
  PointFilter() = default;
  explicit PointFilter(const Vec3& start);

  // One frame ahead: position + velocity, uncertainty grown by the process noise.
  void Predict(const PointFilterNoise& noise);
  // Fuses an observation; returns false when it was a restart (the observation was out of the gate).
  bool Update(const PointObservation& observation);
  // The position moved from outside (its neighbours' rigidity correction): taken as is, with this velocity.
  void Reset(const Vec3& position, const Vec3& velocity);

  Vec3 position() const { return state_.head<3>(); }
  Vec3 velocity() const { return state_.tail<3>(); }

 private:
  Eigen::Matrix<double, 6, 1> state_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> covariance_ = Eigen::Matrix<double, 6, 6>::Zero();
};

}  // namespace p4d::tracker
