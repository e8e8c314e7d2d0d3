// Internal to tracks/: the MuJoCo objects behind SimModel. Included by .cc files only (mujoco.h stays out of the
// public headers).
#pragma once

#include <string>

#include <mujoco/mujoco.h>

#include "tracks/sim/sim_model.h"

namespace p4d {

struct SimModel::Impl {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  std::string source;
  ~Impl() {
    if (data != nullptr) mj_deleteData(data);
    if (model != nullptr) mj_deleteModel(model);
  }
};

// World pose from MuJoCo's position and row-major 3x3 rotation.
inline Eigen::Isometry3d PoseFromMujoco(const mjtNum* position, const mjtNum* rotation_row_major) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = rotation_row_major[3 * r + c];
    pose.translation()[r] = position[r];
  }
  return pose;
}

}  // namespace p4d
