// A MuJoCo model and a sequence of its states: the input of simulation ground truth and of rendered episodes.
//
// The model comes from an MJCF file or from the `model_file` attribute of a robomimic-format HDF5 demo
// (`data/demo_<N>`). Asset files the model names (meshes, textures, height fields, skins, includes) that do not
// exist where the model says are looked up under the asset roots — the paths inside robomimic files point at the
// machine that recorded them — by trying the path's trailing components below each root. Missing assets are one
// InputError listing every missing file and every folder searched.
//
// MuJoCo 2.2 has no mj_setState: a state is written as qpos, qvel and time, followed by mj_forward. mujoco.h
// stays in the .cc files (SimModel::Impl, tracks/sim/sim_internal.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/options.h"

namespace p4d {

struct SimModelOptions {
  // Folders searched, in order, for asset files that are not where the model says. Empty: only the model's own
  // folder (and its meshdir / texturedir) is used.
  std::vector<std::string> asset_roots;
  // For robomimic HDF5 input: the demo whose `model_file` attribute holds the MJCF (group data/demo_<demo>).
  int demo = 0;

  // The fields with their meaning, unit and range (core/options.h): Check() and the CLI flags.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<std::vector<std::string>>{
        "asset_roots", &asset_roots,
        "Folders searched, in order, for mesh / texture files the model names but that are not there"});
    visit(Field<int>{"demo", &demo, "robomimic HDF5: demo index N of data/demo_N, >= 0", AtLeast(0)});
  }
  void Check() const { CheckFields(*this, "SimModelOptions"); }
};

// T states of a model. Time in seconds; qpos [T, nq]; qvel [T, nv] (zeros when the source had positions only).
struct SimStateSequence {
  int nq = 0;
  int nv = 0;
  std::vector<double> time_s;
  std::vector<double> qpos;
  std::vector<double> qvel;
  // Optional [T, action_dim] commanded actions (robomimic's `actions` dataset); empty when the source has none.
  int action_dim = 0;
  std::vector<double> actions;
  int size() const { return static_cast<int>(time_s.size()); }
};

class SimModel {
 public:
  // Loads `path`: an MJCF file (.xml), or a robomimic HDF5 file (.hdf5, .h5). Throws InputError naming the file
  // for unreadable files, a missing demo or model_file attribute, missing assets, and MuJoCo's compile errors.
  static std::unique_ptr<SimModel> Load(const std::string& path, const SimModelOptions& options);
  ~SimModel();
  SimModel(const SimModel&) = delete;
  SimModel& operator=(const SimModel&) = delete;

  const std::string& source() const;  // the path it was loaded from
  int nq() const;
  int nv() const;
  double timestep_s() const;
  int num_cameras() const;
  std::string camera_name(int camera) const;  // "camera<i>" for unnamed cameras
  int num_bodies() const;
  std::string body_name(int body) const;  // "body<i>" for unnamed bodies
  int FindBody(const std::string& name) const;  // -1 when there is none
  int FindCamera(const std::string& name) const;  // -1 when there is none
  int FindJoint(const std::string& name) const;  // -1 when there is none
  std::string joint_name(int joint) const;

  // Writes state t of `states` (qpos, qvel, time) and runs mj_forward. The sequence must match nq / nv.
  void SetState(const SimStateSequence& states, int t);
  // Writes qpos (qvel zero) and runs the kinematics only: cheaper, enough for poses.
  void SetPositions(const double* qpos, double time_s);
  // World pose of a body at the current state.
  Eigen::Isometry3d WorldFromBody(int body) const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  explicit SimModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Reads a state sequence for `model`:
//  - CSV (.csv, '#' comments, commas or spaces): rows of either [time, qpos, qvel] (robomimic's flattened
//    `states`, 1 + nq + nv values) or qpos alone (nq values; time = row * timestep).
//  - HDF5 (.hdf5, .h5): robomimic's `data/demo_<demo>/states` [T, 1 + nq + nv], or a `qpos` dataset [T, nq] at
//    the root or in that group. The demo's `actions` [T, A] are read too when present (rows must match).
// Throws InputError naming the file, the row and the expected widths.
SimStateSequence ReadSimStates(const std::string& path, const SimModel& model, int demo = 0);
// Writes [time, qpos, qvel] rows as CSV with 17 significant digits (exact round trip), atomically.
void WriteSimStatesCsv(const SimStateSequence& states, const std::string& path);

}  // namespace p4d
