#include "tracks/sim/sim_task.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/random.h"
#include "core/yaml_fields.h"
#include "tracks/sim/sim_internal.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

constexpr int kIkIterations = 100;        // Gauss–Newton steps per keyframe
constexpr double kIkStep = 1e-6;          // finite-difference step of the Jacobian (rad or m)
constexpr double kIkDamping = 1e-6;       // Levenberg damping of the normal equations
constexpr double kIkTolerance_m = 1e-7;   // stop when the position error is below this
constexpr double kHeadingWeight_m = 0.1;  // metres per radian of gripper heading error in the residual

std::array<double, 2> Range(const Fields& fields, const YAML::Node& node, const std::string& field) {
  if (!node[field]) return {0, 0};
  const std::vector<double> values = fields.Numbers(node[field], field, 2);
  if (!(values[0] <= values[1])) {
    throw InputError(fields.path(), fields.Name(field), "[low, high] with low <= high",
                     std::to_string(values[0]) + ", " + std::to_string(values[1]));
  }
  return {values[0], values[1]};
}

std::array<double, 3> Vector3(const Fields& fields, const YAML::Node& node, const std::string& field) {
  if (!node[field]) return {0, 0, 0};
  const std::vector<double> values = fields.Numbers(node[field], field, 3);
  return {values[0], values[1], values[2]};
}

YAML::Node RequireList(const Fields& fields, const YAML::Node& root, const std::string& field) {
  const YAML::Node node = root[field];
  if (!node) return YAML::Node(YAML::NodeType::Sequence);
  if (!node.IsSequence()) throw InputError(fields.path(), field, "a list", Describe(node));
  return node;
}

void ReadRandomise(const Fields& fields, const YAML::Node& root, SimTask* task) {
  const YAML::Node list = RequireList(fields, root, "randomise");
  for (size_t i = 0; i < list.size(); ++i) {
    const Fields item(fields.path(), "randomise[" + std::to_string(i) + "]");
    SimTaskRandomisation r;
    if (list[i]["body"]) r.body = item.Get<std::string>(list[i], "body", "a body name");
    if (list[i]["joint"]) r.joint = item.Get<std::string>(list[i], "joint", "a joint name");
    if (r.body.empty() == r.joint.empty()) {
      throw InputError(fields.path(), item.Name("body"), "either a body or a joint", Describe(list[i]));
    }
    // A body takes offsets, a joint a value: the other kind's keys would be ignored.
    if (r.body.empty()) {
      item.CheckKeys(list[i], {"joint", "value"});
      item.Require(list[i], "value");
    } else {
      item.CheckKeys(list[i], {"body", "x_m", "y_m", "yaw_rad"});
    }
    r.x_m = Range(item, list[i], "x_m");
    r.y_m = Range(item, list[i], "y_m");
    r.yaw_rad = Range(item, list[i], "yaw_rad");
    r.value = Range(item, list[i], "value");
    task->randomise.push_back(r);
  }
}

void ReadFollow(const Fields& fields, const YAML::Node& root, SimTask* task) {
  const YAML::Node list = RequireList(fields, root, "follow");
  for (size_t i = 0; i < list.size(); ++i) {
    const Fields item(fields.path(), "follow[" + std::to_string(i) + "]");
    item.CheckKeys(list[i], {"body", "keyframes"});
    SimTaskFollow f;
    f.body = item.Get<std::string>(list[i], "body", "a body name");
    const YAML::Node keyframes = item.Require(list[i], "keyframes");
    if (!keyframes.IsSequence()) throw InputError(fields.path(), item.Name("keyframes"), "a list", Describe(keyframes));
    for (size_t k = 0; k < keyframes.size(); ++k) {
      const int index = item.As<int>(keyframes[k], "keyframes[" + std::to_string(k) + "]", "a keyframe index");
      if (index < 1 || index >= static_cast<int>(task->motion.keyframes.size())) {
        throw InputError(fields.path(), item.Name("keyframes[" + std::to_string(k) + "]"),
                         "an index into the motion's " + std::to_string(task->motion.keyframes.size()) +
                             " keyframes after the first (the robot's start pose, the same in every episode)",
                         std::to_string(index));
      }
      f.keyframes.push_back(index);
    }
    for (const SimTaskRandomisation& r : task->randomise) {  // the gripper follows the body's position, not its turn
      if (r.body == f.body && (r.yaw_rad[0] != 0 || r.yaw_rad[1] != 0)) {
        throw InputError(fields.path(), "randomise yaw_rad of '" + f.body + "'",
                         "no turn of a body that keyframes follow (retargeting moves the gripper, keeps its heading)",
                         "a yaw range");
      }
    }
    task->follow.push_back(f);
  }
}

void ReadGrasp(const Fields& fields, const YAML::Node& root, SimTask* task) {
  const YAML::Node node = fields.Require(root, "grasp");
  const Fields item(fields.path(), "grasp");
  item.CheckKeys(node, {"body", "gripper", "fingers", "closed_at", "point_m", "max_distance_m"});
  SimTaskGrasp& g = task->grasp;
  g.body = item.Get<std::string>(node, "body", "a body name");
  g.gripper = item.Get<std::string>(node, "gripper", "a body name");
  const YAML::Node fingers = item.Require(node, "fingers");
  if (!fingers.IsSequence() || fingers.size() == 0) {
    throw InputError(fields.path(), item.Name("fingers"), "a non-empty list of joint names", Describe(fingers));
  }
  for (size_t i = 0; i < fingers.size(); ++i) {
    g.fingers.push_back(item.As<std::string>(fingers[i], "fingers[" + std::to_string(i) + "]", "a joint name"));
  }
  g.closed_at = item.Get<double>(node, "closed_at", "a finger closure (joint units)");
  g.point_m = Vector3(item, node, "point_m");
  g.max_distance_m = item.Get<double>(node, "max_distance_m", "a distance in metres");
  if (!(g.max_distance_m > 0)) {
    throw InputError(fields.path(), item.Name("max_distance_m"), "a positive distance",
                     std::to_string(g.max_distance_m));
  }
}

void ReadSuccess(const Fields& fields, const YAML::Node& root, SimTask* task) {
  const YAML::Node node = fields.Require(root, "success");
  const Fields item(fields.path(), "success");
  item.CheckKeys(node, {"body", "relative_to", "offset_m", "within_m", "joint", "range"});
  SimTaskSuccess& s = task->success;
  if (node["body"]) s.body = item.Get<std::string>(node, "body", "a body name");
  if (node["joint"]) s.joint = item.Get<std::string>(node, "joint", "a joint name");
  if (s.body.empty() == s.joint.empty()) {
    throw InputError(fields.path(), "success", "either a body (and within_m) or a joint (and range)", Describe(node));
  }
  if (node["relative_to"]) s.relative_to = item.Get<std::string>(node, "relative_to", "a body name");
  s.offset_m = Vector3(item, node, "offset_m");
  if (!s.body.empty()) {
    s.within_m = item.Get<double>(node, "within_m", "a distance in metres");
    if (!(s.within_m > 0))
      throw InputError(fields.path(), item.Name("within_m"), "a positive distance", std::to_string(s.within_m));
  } else {
    if (!node["range"]) throw InputError(fields.path(), item.Name("range"), "[low, high] of the joint", "none");
    s.range = Range(item, node, "range");
  }
}

double Heading(const Eigen::Isometry3d& world_from_body) {
  const Eigen::Vector3d x = world_from_body.linear().col(0);
  return std::atan2(x.y(), x.x());
}

double WrapAngle(double angle) { return std::remainder(angle, 2 * M_PI); }

}  // namespace

SimTask ReadTask(const std::string& path) {
  SimTask task = ReadYaml(path, [&](const YAML::Node& root) -> SimTask {
    const Fields fields(path, "");
    if (!root.IsMap()) throw InputError(path, "document", "a mapping", Describe(root));
    fields.CheckKeys(root, {"format_version", "motion", "robot_root_body", "randomise", "follow", "grasp", "success",
                            "rollout_duration_factor"});
    const int version = fields.Get<int>(root, "format_version", "an integer");
    if (version != 1) throw InputError(path, "format_version", "1", std::to_string(version));
    SimTask t;
    t.path = path;
    t.motion_path = (fs::path(path).parent_path() / fields.Get<std::string>(root, "motion", "a motion file")).string();
    t.motion = ReadMotionScript(t.motion_path);
    t.robot_root_body = fields.Get<std::string>(root, "robot_root_body", "a body name");
    if (root["rollout_duration_factor"]) {
      t.rollout_duration_factor = fields.Get<double>(root, "rollout_duration_factor", "a factor");
      if (!(t.rollout_duration_factor >= 1 && t.rollout_duration_factor <= 10)) {
        throw InputError(path, "rollout_duration_factor", "a factor in [1, 10]",
                         std::to_string(t.rollout_duration_factor));
      }
    }
    ReadRandomise(fields, root, &t);
    ReadFollow(fields, root, &t);
    ReadGrasp(fields, root, &t);
    ReadSuccess(fields, root, &t);
    return t;
  });
  return task;
}

namespace {

int RequireBody(const SimTask& task, const SimModel& model, const std::string& name, const std::string& field) {
  const int body = model.FindBody(name);
  if (body < 0) throw InputError(task.path, field, "a body of " + model.source(), "'" + name + "'");
  return body;
}

int RequireJoint(const SimTask& task, const SimModel& model, const std::string& name, const std::string& field,
                 bool one_dof) {
  const int joint = model.FindJoint(name);
  if (joint < 0) throw InputError(task.path, field, "a joint of " + model.source(), "'" + name + "'");
  const int type = model.impl().model->jnt_type[joint];
  if (one_dof && type != mjJNT_HINGE && type != mjJNT_SLIDE) {
    throw InputError(task.path, field, "a hinge or slide joint", "'" + name + "' of another kind");
  }
  return joint;
}

// The free joint of a body, or InputError.
int FreeJointOf(const SimTask& task, const SimModel& model, int body, const std::string& field) {
  const mjModel* m = model.impl().model;
  if (m->body_jntnum[body] != 1 || m->jnt_type[m->body_jntadr[body]] != mjJNT_FREE) {
    throw InputError(task.path, field, "a body on one free joint", "'" + model.body_name(body) + "'");
  }
  return m->body_jntadr[body];
}

}  // namespace

void CheckTask(const SimTask& task, const SimModel& model) {
  RequireBody(task, model, task.robot_root_body, "robot_root_body");
  for (size_t k = 0; k < task.motion.keyframes.size(); ++k) {
    for (const auto& [name, value] : task.motion.keyframes[k].joints) {
      RequireJoint(task, model, name, "motion keyframes[" + std::to_string(k) + "].joints", true);
    }
  }
  for (size_t i = 0; i < task.randomise.size(); ++i) {
    const std::string field = "randomise[" + std::to_string(i) + "]";
    const SimTaskRandomisation& r = task.randomise[i];
    if (!r.body.empty()) FreeJointOf(task, model, RequireBody(task, model, r.body, field + ".body"), field + ".body");
    if (!r.joint.empty()) RequireJoint(task, model, r.joint, field + ".joint", true);
  }
  for (size_t i = 0; i < task.follow.size(); ++i) {
    RequireBody(task, model, task.follow[i].body, "follow[" + std::to_string(i) + "].body");
  }
  const int grasped = RequireBody(task, model, task.grasp.body, "grasp.body");
  const mjModel* m = model.impl().model;
  const int grasped_type = m->body_jntnum[grasped] == 1 ? m->jnt_type[m->body_jntadr[grasped]] : -1;
  if (grasped_type != mjJNT_FREE && grasped_type != mjJNT_SLIDE && grasped_type != mjJNT_HINGE) {
    throw InputError(task.path, "grasp.body", "a body on exactly one free, slide or hinge joint",
                     "'" + task.grasp.body + "'");
  }
  for (const SimKeyframe& keyframe : task.motion.keyframes) {
    for (const auto& [name, value] : keyframe.joints) {
      if (model.FindJoint(name) == m->body_jntadr[grasped]) {
        throw InputError(task.motion_path, "keyframes joint '" + name + "'", "a joint that the grasp alone moves",
                         "the grasped body's joint");
      }
    }
  }
  RequireBody(task, model, task.grasp.gripper, "grasp.gripper");
  for (size_t i = 0; i < task.grasp.fingers.size(); ++i) {
    RequireJoint(task, model, task.grasp.fingers[i], "grasp.fingers[" + std::to_string(i) + "]", true);
  }
  if (!task.success.body.empty()) RequireBody(task, model, task.success.body, "success.body");
  if (!task.success.relative_to.empty()) RequireBody(task, model, task.success.relative_to, "success.relative_to");
  if (!task.success.joint.empty()) RequireJoint(task, model, task.success.joint, "success.joint", true);
}

std::vector<double> RandomInitialState(const SimTask& task, const SimModel& model, uint64_t seed) {
  const mjModel* m = model.impl().model;
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  // The robot starts where the motion starts (its first keyframe), as in the demonstrations.
  for (const auto& [name, value] : task.motion.keyframes.front().joints)
    qpos[m->jnt_qposadr[model.FindJoint(name)]] = value;
  Random random{seed};
  auto uniform = [&](const std::array<double, 2>& range) {
    return range[0] + (range[1] - range[0]) * random.Uniform();
  };
  for (const SimTaskRandomisation& r : task.randomise) {
    // Every range is drawn, used or not, so that one entry's draws do not depend on another's kind.
    const double dx = uniform(r.x_m), dy = uniform(r.y_m), yaw = uniform(r.yaw_rad), value = uniform(r.value);
    if (!r.joint.empty()) {
      qpos[m->jnt_qposadr[model.FindJoint(r.joint)]] = value;
      continue;
    }
    const int address = m->jnt_qposadr[FreeJointOf(task, model, model.FindBody(r.body), "randomise.body")];
    qpos[address] += dx;
    qpos[address + 1] += dy;
    const Eigen::Quaterniond q(qpos[address + 3], qpos[address + 4], qpos[address + 5], qpos[address + 6]);
    const Eigen::Quaterniond turned = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * q;
    qpos[address + 3] = turned.w();
    qpos[address + 4] = turned.x();
    qpos[address + 5] = turned.y();
    qpos[address + 6] = turned.z();
  }
  return qpos;
}

namespace {

// The joint values of keyframe k of the motion (joints it does not name hold their last value, as sim_script.h).
std::vector<double> KeyframeQpos(const SimMotionScript& motion, const SimModel& model, const std::vector<double>& base,
                                 size_t k) {
  const mjModel* m = model.impl().model;
  std::vector<double> qpos = base;
  for (size_t i = 0; i <= k; ++i) {
    for (const auto& [name, value] : motion.keyframes[i].joints) qpos[m->jnt_qposadr[model.FindJoint(name)]] = value;
  }
  return qpos;
}

// Joints of keyframe k that move the gripper (one degree of freedom each).
std::vector<int> GripperJoints(const SimMotionScript& motion, const SimModel& model, int gripper, size_t k) {
  const mjModel* m = model.impl().model;
  std::vector<int> joints;
  for (size_t i = 0; i <= k; ++i) {
    for (const auto& [name, value] : motion.keyframes[i].joints) {
      const int joint = model.FindJoint(name);
      bool moves = false;  // the joint's body is the gripper or one of its ancestors
      for (int b = gripper; b > 0 && !moves; b = m->body_parentid[b]) moves = m->jnt_bodyid[joint] == b;
      if (moves && std::find(joints.begin(), joints.end(), joint) == joints.end()) joints.push_back(joint);
    }
  }
  return joints;
}

// Solves the joints for a gripper target position and heading; returns the remaining position error (m).
double SolveGripper(SimModel* model, int gripper, const std::vector<int>& joints, const Eigen::Vector3d& target,
                    double target_heading, std::vector<double>* qpos) {
  const mjModel* m = model->impl().model;
  auto residual = [&](const std::vector<double>& q) {
    model->SetPositions(q.data(), 0);
    const Eigen::Isometry3d pose = model->WorldFromBody(gripper);
    Eigen::Vector4d r;
    r.head<3>() = pose.translation() - target;
    r[3] = kHeadingWeight_m * WrapAngle(Heading(pose) - target_heading);
    return r;
  };
  const int n = static_cast<int>(joints.size());
  Eigen::Vector4d r = residual(*qpos);
  for (int iteration = 0; iteration < kIkIterations && r.head<3>().norm() > kIkTolerance_m; ++iteration) {
    Eigen::MatrixXd jacobian(4, n);
    for (int j = 0; j < n; ++j) {
      std::vector<double> q = *qpos;
      q[m->jnt_qposadr[joints[j]]] += kIkStep;
      jacobian.col(j) = (residual(q) - r) / kIkStep;
    }
    const Eigen::MatrixXd normal = jacobian.transpose() * jacobian + kIkDamping * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd step = normal.ldlt().solve(-jacobian.transpose() * r);
    for (int j = 0; j < n; ++j) {
      double& value = (*qpos)[m->jnt_qposadr[joints[j]]];
      value += step[j];
      if (m->jnt_limited[joints[j]])
        value = std::clamp(value, m->jnt_range[2 * joints[j]], m->jnt_range[2 * joints[j] + 1]);
    }
    r = residual(*qpos);
  }
  return r.head<3>().norm();
}

}  // namespace

SimMotionScript RetargetMotion(const SimTask& task, SimModel* model, const std::vector<double>& initial_qpos,
                               double* max_error_m) {
  const mjModel* m = model->impl().model;
  const std::vector<double> nominal(m->qpos0, m->qpos0 + m->nq);
  const int gripper = model->FindBody(task.grasp.gripper);
  SimMotionScript motion = task.motion;
  *max_error_m = 0;
  for (const SimTaskFollow& follow : task.follow) {
    const int body = model->FindBody(follow.body);
    model->SetPositions(nominal.data(), 0);
    const Eigen::Vector3d nominal_position = model->WorldFromBody(body).translation();
    model->SetPositions(initial_qpos.data(), 0);
    const Eigen::Vector3d offset = model->WorldFromBody(body).translation() - nominal_position;
    for (int k : follow.keyframes) {
      std::vector<double> qpos = KeyframeQpos(task.motion, *model, nominal, k);
      model->SetPositions(qpos.data(), 0);
      const Eigen::Isometry3d nominal_gripper = model->WorldFromBody(gripper);
      const std::vector<int> joints = GripperJoints(task.motion, *model, gripper, k);
      const double error =
          SolveGripper(model, gripper, joints, nominal_gripper.translation() + offset, Heading(nominal_gripper), &qpos);
      *max_error_m = std::max(*max_error_m, error);
      for (auto& [name, value] : motion.keyframes[k].joints) value = qpos[m->jnt_qposadr[model->FindJoint(name)]];
      for (int joint : joints) {  // joints the keyframe inherited but the solution changed are named there now
        const std::string name = model->joint_name(joint);
        auto& named = motion.keyframes[k].joints;
        if (std::none_of(named.begin(), named.end(), [&](const auto& entry) { return entry.first == name; })) {
          named.emplace_back(name, qpos[m->jnt_qposadr[joint]]);
        }
      }
    }
  }
  motion.grasps.clear();  // the grasp rule decides
  return motion;
}

SimGraspRule::SimGraspRule(const SimTask& task, const SimModel& model) {
  const mjModel* m = model.impl().model;
  body_ = model.FindBody(task.grasp.body);
  gripper_ = model.FindBody(task.grasp.gripper);
  P4D_CHECK(body_ >= 0 && gripper_ >= 0, "grasp bodies checked by CheckTask");
  P4D_CHECK(m->body_jntnum[body_] == 1, "the grasped body has one joint");
  joint_ = m->body_jntadr[body_];
  type_ = m->jnt_type[joint_];
  for (const std::string& finger : task.grasp.fingers) {
    finger_addresses_.push_back(m->jnt_qposadr[model.FindJoint(finger)]);
  }
  closed_at_ = task.grasp.closed_at;
  max_distance_m_ = task.grasp.max_distance_m;
  point_m_ = Eigen::Vector3d(task.grasp.point_m[0], task.grasp.point_m[1], task.grasp.point_m[2]);
}

void SimGraspRule::Update(SimModel* model, std::vector<double>* qpos, double time_s) {
  const mjModel* m = model->impl().model;
  model->SetPositions(qpos->data(), time_s);
  double closure = 0;
  for (int address : finger_addresses_) closure += (*qpos)[address] / finger_addresses_.size();
  const Eigen::Isometry3d world_from_gripper = model->WorldFromBody(gripper_);
  if (holding_ && closure < closed_at_) holding_ = false;
  // A grasp begins when the fingers close (the closure crosses closed_at from below), not whenever closed fingers
  // pass near the body.
  const bool closing = closure >= closed_at_ && previous_closure_ < closed_at_;
  previous_closure_ = closure;
  if (!holding_ && closing) {
    const Eigen::Vector3d grasp_point = model->WorldFromBody(body_) * point_m_;
    if ((grasp_point - world_from_gripper.translation()).norm() <= max_distance_m_) {
      holding_ = true;
      ++grasps_started_;
      follow_ = BeginGraspFollow(*model, body_, gripper_, *qpos);
    }
  }
  if (!holding_) return;
  ApplyGraspFollow(follow_, *model, gripper_, qpos);
  const int address = m->jnt_qposadr[joint_];
  if (m->jnt_limited[joint_] && type_ != mjJNT_FREE) {
    (*qpos)[address] = std::clamp((*qpos)[address], m->jnt_range[2 * joint_], m->jnt_range[2 * joint_ + 1]);
  }
  model->SetPositions(qpos->data(), time_s);
}

SimStateSequence RunTaskDemo(const SimTask& task, SimModel* model, const std::vector<double>& initial_qpos,
                             double* max_ik_error_m, bool* holding_at_end) {
  const SimMotionScript motion = RetargetMotion(task, model, initial_qpos, max_ik_error_m);
  // The keyframed joints from the script (no grasps), the grasp rule on top, frame by frame.
  SimStateSequence keyed = RunMotionScript(model, motion);
  const mjModel* m = model->impl().model;
  std::vector<int> keyed_addresses;
  for (const SimKeyframe& keyframe : motion.keyframes) {
    for (const auto& [name, value] : keyframe.joints) keyed_addresses.push_back(m->jnt_qposadr[model->FindJoint(name)]);
  }
  SimGraspRule rule(task, *model);
  std::vector<double> qpos = initial_qpos;
  for (int f = 0; f < keyed.size(); ++f) {
    double* row = &keyed.qpos[static_cast<size_t>(f) * m->nq];
    for (int address : keyed_addresses) qpos[address] = row[address];
    rule.Update(model, &qpos, keyed.time_s[f]);
    std::copy(qpos.begin(), qpos.end(), row);
  }
  SetFiniteDifferenceVelocities(*model, motion.fps, &keyed);
  if (holding_at_end != nullptr) *holding_at_end = rule.holding();
  return keyed;
}

bool TaskSucceeded(const SimTask& task, const SimModel& model, const std::vector<double>& qpos, double* measure) {
  const SimTaskSuccess& s = task.success;
  if (!s.joint.empty()) {
    const double value = qpos[model.impl().model->jnt_qposadr[model.FindJoint(s.joint)]];
    *measure = std::max({0.0, s.range[0] - value, value - s.range[1]});
    return *measure == 0;
  }
  const Eigen::Vector3d offset(s.offset_m[0], s.offset_m[1], s.offset_m[2]);
  const Eigen::Vector3d goal =
      s.relative_to.empty() ? offset : Eigen::Vector3d(model.WorldFromBody(model.FindBody(s.relative_to)) * offset);
  *measure = (model.WorldFromBody(model.FindBody(s.body)).translation() - goal).norm();
  return *measure <= s.within_m;
}

std::vector<SimJointInfo> JointInfo(const SimModel& model, const std::vector<int>& joints) {
  const mjModel* m = model.impl().model;
  std::vector<SimJointInfo> info;
  for (int j : joints) {
    const bool limited = m->jnt_limited[j] != 0;
    info.push_back(
        {m->jnt_qposadr[j], limited ? m->jnt_range[2 * j] : -HUGE_VAL, limited ? m->jnt_range[2 * j + 1] : HUGE_VAL});
  }
  return info;
}

std::vector<int> RobotJoints(const SimModel& model, const std::string& robot_root_body) {
  const mjModel* m = model.impl().model;
  SimLabelOptions labels;
  labels.robot_root_body = robot_root_body;
  const std::vector<PointLabel> body_labels = BodyLabels(model, labels);
  std::vector<int> joints;
  for (int j = 0; j < m->njnt; ++j) {
    const bool one_dof = m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE;
    if (one_dof && body_labels[m->jnt_bodyid[j]] == PointLabel::kRobot) joints.push_back(j);
  }
  return joints;
}

}  // namespace p4d
