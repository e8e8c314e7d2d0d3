// The robot's known geometry: its MuJoCo model (MJCF) posed frame by frame from the episode's joint positions.
//
// proprio.csv holds the robot's joint positions per frame; its "# frame, <joint>, ..." comment line names the
// columns after joints of the model. Every other joint stays at the model's default (qpos0). Used by the tracker
// (robot parts posed by forward kinematics instead of tracked) and by `p4d segment` (pixels on the robot's
// surface labelled with its body, which separates the robot from what it touches).
// Not thread-safe (one MuJoCo model and data).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/episode.h"
#include "geometry/known_bodies.h"

namespace p4d {

class SimModel;

class RobotKinematics : public PosedBodies {
 public:
  // Loads the model and `episode`/proprio.csv. Throws InputError naming the file for a missing proprio.csv, a
  // header without column names, a column that is no joint of the model, a malformed row, or an episode frame
  // without a row (and the model loader's errors).
  RobotKinematics(const std::string& model_path, const Episode& episode);
  ~RobotKinematics() override;
  RobotKinematics(const RobotKinematics&) = delete;
  RobotKinematics& operator=(const RobotKinematics&) = delete;

  // The body of that name when the proprio joints alone move it (every joint on its chain to the world is a
  // proprio column), else -1.
  int FindPosedBody(const std::string& name) const override;
  // World poses of `bodies` at episode frame number `frame`.
  std::vector<Eigen::Isometry3d> Poses(int64_t frame, const std::vector<int>& bodies) override;
  // The robot: the subtree of the world's child body that holds the proprio joints, limited to the bodies the
  // proprio joints alone move. Body ids of the model.
  std::vector<int> RobotBodies() const;
  std::string BodyName(int body) const;
  SimModel* model() { return model_.get(); }

 private:
  std::unique_ptr<SimModel> model_;
  std::vector<int> address_;
  std::map<int64_t, std::vector<double>> rows_;
};

// The robot's surface as KnownBodies for RunSegment: points sampled on the drawn geoms of RobotBodies() (area
// weighted, `points_per_m2` per square metre, seeded), moved frame by frame by the kinematics.
std::unique_ptr<KnownBodies> MakeRobotSurface(const std::string& model_path, const Episode& episode,
                                              double points_per_m2, uint64_t seed);

}  // namespace p4d
