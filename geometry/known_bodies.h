// Bodies whose geometry is known at every frame — the robot, from its model and the episode's joint positions.
// Interfaces only: the implementation (tracks/sim/robot_kinematics.h) needs MuJoCo, and the stages that use these
// (segmentation, the tracker) stay free of it; the command line builds the implementation and hands it over.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace p4d {

// Surfaces, for segmentation (geometry/segment/segment.h): any pixel near a known body's surface is that body.
class KnownBodies {
 public:
  virtual ~KnownBodies() = default;
  virtual std::vector<std::string> BodyNames() const = 0;
  // Points on the bodies' surfaces at episode frame index `frame_index`, world frame, metres, spaced well below
  // SegmentOptions::known_body_distance_m; body[i] indexes BodyNames().
  virtual void SurfaceAt(int frame_index, std::vector<Eigen::Vector3f>* points_in_world, std::vector<int>* body) = 0;
};

// Poses, for the tracker (tracks/tracker/tracker.h): robot parts are posed instead of tracked.
class PosedBodies {
 public:
  virtual ~PosedBodies() = default;
  // The id of the body of that name when the known joints alone move it, else -1.
  virtual int FindPosedBody(const std::string& name) const = 0;
  // World poses of `bodies` (ids from FindPosedBody) at episode frame number `frame`.
  virtual std::vector<Eigen::Isometry3d> Poses(int64_t frame, const std::vector<int>& bodies) = 0;
};

}  // namespace p4d
