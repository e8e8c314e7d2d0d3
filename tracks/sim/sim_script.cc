#include "tracks/sim/sim_script.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/error.h"
#include "core/yaml_fields.h"
#include "tracks/sim/sim_internal.h"

namespace p4d {

namespace {

// A script runs at most this many states (fps x duration_s): 10^7 is 46 hours at 60 fps.
constexpr double kMaxStates = 1e7;

// Every key of `node` is one of `known` (listed in the message).
void RequireKnownKeys(const std::string& path, const Fields& fields, const YAML::Node& node,
                      const std::vector<std::string>& known) {
  if (!node.IsMap()) return;
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  for (const auto& entry : node) {
    const std::string key = entry.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      throw InputError(path, fields.Name(key), "one of " + list, "an unknown field");
    }
  }
}

}  // namespace

SimMotionScript ReadMotionScript(const std::string& path) {
  return ReadYaml(path, [&](const YAML::Node& root) -> SimMotionScript {
    const Fields fields(path, "");
    if (!root.IsMap()) throw InputError(path, "document", "a mapping", Describe(root));
    RequireKnownKeys(path, fields, root, {"format_version", "fps", "duration_s", "keyframes", "grasps"});
    const int version = fields.Get<int>(root, "format_version", "an integer");
    if (version != 1) throw InputError(path, "format_version", "1", std::to_string(version));
    SimMotionScript script;
    script.fps = fields.Get<double>(root, "fps", "a number of frames per second");
    if (!(script.fps > 0 && script.fps <= 1000)) {
      throw InputError(path, "fps", "a frame rate in (0, 1000]", std::to_string(script.fps));
    }
    if (root["duration_s"]) {
      script.duration_s = fields.Get<double>(root, "duration_s", "seconds");
      if (!(script.duration_s > 0 && script.duration_s * script.fps <= kMaxStates)) {
        throw InputError(path, "duration_s",
                         "a positive duration of at most " + std::to_string(static_cast<int64_t>(kMaxStates)) +
                             " states (duration_s x fps)",
                         fields.As<std::string>(root["duration_s"], "duration_s", "seconds"));
      }
    }
    const YAML::Node keyframes = fields.Require(root, "keyframes");
    if (!keyframes.IsSequence() || keyframes.size() == 0) {
      throw InputError(path, "keyframes", "a non-empty list", Describe(keyframes));
    }
    for (size_t i = 0; i < keyframes.size(); ++i) {
      const Fields item(path, "keyframes[" + std::to_string(i) + "]");
      RequireKnownKeys(path, item, keyframes[i], {"t", "joints"});
      SimKeyframe keyframe;
      keyframe.time_s = item.Get<double>(keyframes[i], "t", "a time in seconds");
      if (i > 0 && !(keyframe.time_s > script.keyframes.back().time_s)) {
        throw InputError(path, item.Name("t"), "a time after the previous keyframe's",
                         std::to_string(keyframe.time_s));
      }
      const YAML::Node joints = item.Require(keyframes[i], "joints");
      if (!joints.IsMap()) throw InputError(path, item.Name("joints"), "a mapping joint: value", Describe(joints));
      for (const auto& entry : joints) {
        const std::string joint = entry.first.as<std::string>();
        keyframe.joints.emplace_back(joint, item.As<double>(entry.second, "joints." + joint, "a number"));
      }
      script.keyframes.push_back(keyframe);
    }
    if (const YAML::Node grasps = root["grasps"]) {
      if (!grasps.IsSequence()) throw InputError(path, "grasps", "a list", Describe(grasps));
      for (size_t i = 0; i < grasps.size(); ++i) {
        const Fields item(path, "grasps[" + std::to_string(i) + "]");
        RequireKnownKeys(path, item, grasps[i], {"body", "gripper", "from_s", "to_s"});
        SimGrasp grasp;
        grasp.body = item.Get<std::string>(grasps[i], "body", "a body name");
        grasp.gripper = item.Get<std::string>(grasps[i], "gripper", "a body name");
        grasp.from_s = item.Get<double>(grasps[i], "from_s", "a time in seconds");
        grasp.to_s = item.Get<double>(grasps[i], "to_s", "a time in seconds");
        if (!(grasp.to_s > grasp.from_s)) {
          throw InputError(path, item.Name("to_s"), "a time after from_s (" + std::to_string(grasp.from_s) + ")",
                           std::to_string(grasp.to_s));
        }
        script.grasps.push_back(grasp);
      }
    }
    if (script.duration_s == 0) script.duration_s = script.keyframes.back().time_s;
    if (!(script.duration_s > 0 && script.duration_s * script.fps <= kMaxStates)) {
      throw InputError(path, "keyframes", "a last keyframe time in (0, " +
                       std::to_string(static_cast<int64_t>(kMaxStates)) + " / fps] s (the script's duration)",
                       std::to_string(script.duration_s));
    }
    return script;
  });
}

namespace {

// Joint value at time t from its own keyframes (smoothstep between them, held outside).
double Interpolate(const std::vector<std::pair<double, double>>& keys, double t) {
  if (t <= keys.front().first) return keys.front().second;
  if (t >= keys.back().first) return keys.back().second;
  for (size_t i = 1; i < keys.size(); ++i) {
    if (t <= keys[i].first) {
      const double s = (t - keys[i - 1].first) / (keys[i].first - keys[i - 1].first);
      const double eased = s * s * (3 - 2 * s);
      return keys[i - 1].second + eased * (keys[i].second - keys[i - 1].second);
    }
  }
  return keys.back().second;
}

struct ActiveGrasp {
  int body = -1;
  int gripper = -1;
  int joint = -1;
  int type = -1;
  bool started = false;
  GraspFollow follow;
};

}  // namespace

void SetFiniteDifferenceVelocities(const SimModel& model, double fps, SimStateSequence* states) {
  const mjModel* m = model.impl().model;
  const int num_frames = states->size();
  states->qvel.assign(static_cast<size_t>(num_frames) * m->nv, 0.0);
  for (int f = 0; f < num_frames && num_frames > 1; ++f) {
    const int a = f == 0 ? 0 : f - 1, b = f == 0 ? 1 : f;
    mj_differentiatePos(m, &states->qvel[static_cast<size_t>(f) * m->nv], 1.0 / fps,
                        &states->qpos[static_cast<size_t>(a) * m->nq], &states->qpos[static_cast<size_t>(b) * m->nq]);
  }
}

GraspFollow BeginGraspFollow(const SimModel& model, int body, int gripper, const std::vector<double>& qpos) {
  const mjModel* m = model.impl().model;
  const mjData* d = model.impl().data;
  GraspFollow grasp;
  grasp.joint = m->body_jntadr[body];
  grasp.type = m->jnt_type[grasp.joint];
  const Eigen::Isometry3d world_from_gripper = model.WorldFromBody(gripper);
  grasp.gripper_from_body = world_from_gripper.inverse() * model.WorldFromBody(body);
  grasp.gripper_start = world_from_gripper.translation();
  grasp.axis = Eigen::Vector3d(d->xaxis[3 * grasp.joint], d->xaxis[3 * grasp.joint + 1], d->xaxis[3 * grasp.joint + 2]);
  grasp.anchor =
      Eigen::Vector3d(d->xanchor[3 * grasp.joint], d->xanchor[3 * grasp.joint + 1], d->xanchor[3 * grasp.joint + 2]);
  grasp.q_start = qpos[m->jnt_qposadr[grasp.joint]];
  return grasp;
}

void ApplyGraspFollow(const GraspFollow& grasp, const SimModel& model, int gripper, std::vector<double>* qpos) {
  const mjModel* m = model.impl().model;
  const Eigen::Isometry3d world_from_gripper = model.WorldFromBody(gripper);
  const int address = m->jnt_qposadr[grasp.joint];
  if (grasp.type == mjJNT_FREE) {
    const Eigen::Isometry3d world_from_body = world_from_gripper * grasp.gripper_from_body;
    const Eigen::Quaterniond q(world_from_body.linear());
    for (int k = 0; k < 3; ++k) (*qpos)[address + k] = world_from_body.translation()[k];
    (*qpos)[address + 3] = q.w();
    (*qpos)[address + 4] = q.x();
    (*qpos)[address + 5] = q.y();
    (*qpos)[address + 6] = q.z();
  } else if (grasp.type == mjJNT_SLIDE) {
    (*qpos)[address] = grasp.q_start + grasp.axis.dot(world_from_gripper.translation() - grasp.gripper_start);
  } else {  // hinge: the gripper's angle about the axis since the grasp began
    auto planar = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d r = p - grasp.anchor;
      return Eigen::Vector3d(r - grasp.axis * grasp.axis.dot(r));
    };
    const Eigen::Vector3d a = planar(grasp.gripper_start), b = planar(world_from_gripper.translation());
    (*qpos)[address] = grasp.q_start + std::atan2(grasp.axis.dot(a.cross(b)), a.dot(b));
  }
}

SimStateSequence RunMotionScript(SimModel* model, const SimMotionScript& script) {
  const mjModel* m = model->impl().model;
  const std::string& where = model->source();

  // Per joint: its value at every keyframe. A keyframe that does not mention a joint keeps its previous value;
  // before its first mention a joint holds the first value it is given.
  std::map<int, std::vector<std::pair<double, double>>> keys;
  std::vector<std::map<int, double>> given(script.keyframes.size());
  for (size_t k = 0; k < script.keyframes.size(); ++k) {
    for (const auto& [name, value] : script.keyframes[k].joints) {
      const int joint = model->FindJoint(name);
      if (joint < 0) throw InputError(where, "joint", "a joint of the model (motion keyframes)", "'" + name + "'");
      if (m->jnt_type[joint] == mjJNT_FREE || m->jnt_type[joint] == mjJNT_BALL) {
        throw InputError(where, "joint '" + name + "'", "a hinge or slide joint (free bodies move by grasps)",
                         "a free or ball joint");
      }
      given[k][joint] = value;
      keys[joint];
    }
  }
  for (auto& [joint, joint_keys] : keys) {
    double value = 0;
    for (size_t k = 0; k < given.size(); ++k) {
      if (given[k].count(joint)) {
        value = given[k][joint];
        break;
      }
    }
    for (size_t k = 0; k < given.size(); ++k) {
      if (given[k].count(joint)) value = given[k][joint];
      joint_keys.emplace_back(script.keyframes[k].time_s, value);
    }
  }
  std::vector<ActiveGrasp> grasps;
  for (const SimGrasp& g : script.grasps) {
    ActiveGrasp grasp;
    grasp.body = model->FindBody(g.body);
    grasp.gripper = model->FindBody(g.gripper);
    if (grasp.body < 0) throw InputError(where, "grasps.body", "a body of the model", "'" + g.body + "'");
    if (grasp.gripper < 0) throw InputError(where, "grasps.gripper", "a body of the model", "'" + g.gripper + "'");
    if (m->body_jntnum[grasp.body] != 1) {
      throw InputError(where, "grasped body '" + g.body + "'", "exactly one joint (free, slide or hinge)",
                       std::to_string(m->body_jntnum[grasp.body]) + " joints");
    }
    grasp.joint = m->body_jntadr[grasp.body];
    grasp.type = m->jnt_type[grasp.joint];
    if (grasp.type == mjJNT_BALL) {
      throw InputError(where, "grasped body '" + g.body + "'", "a free, slide or hinge joint", "a ball joint");
    }
    if (keys.count(grasp.joint)) {
      throw InputError(where, "grasped body '" + g.body + "'", "a joint moved by the grasp only",
                       "a joint that keyframes also move");
    }
    grasps.push_back(grasp);
  }

  SimStateSequence states;
  states.nq = m->nq;
  states.nv = m->nv;
  P4D_CHECK(!script.keyframes.empty() && script.fps > 0, "a motion script without keyframes or frame rate");
  const double duration_s = script.duration_s > 0 ? script.duration_s : script.keyframes.back().time_s;
  const int num_frames = static_cast<int>(std::floor(duration_s * script.fps + 1e-9)) + 1;
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  for (int f = 0; f < num_frames; ++f) {
    const double t = f / script.fps;
    for (const auto& [joint, joint_keys] : keys) qpos[m->jnt_qposadr[joint]] = Interpolate(joint_keys, t);
    model->SetPositions(qpos.data(), t);
    for (size_t i = 0; i < grasps.size(); ++i) {
      const SimGrasp& spec = script.grasps[i];
      ActiveGrasp& grasp = grasps[i];
      if (t < spec.from_s - 1e-9 || t > spec.to_s + 1e-9) continue;
      if (!grasp.started) {
        grasp.started = true;
        grasp.follow = BeginGraspFollow(*model, grasp.body, grasp.gripper, qpos);
      }
      ApplyGraspFollow(grasp.follow, *model, grasp.gripper, &qpos);
      model->SetPositions(qpos.data(), t);
    }
    states.time_s.push_back(t);
    states.qpos.insert(states.qpos.end(), qpos.begin(), qpos.end());
  }
  SetFiniteDifferenceVelocities(*model, script.fps, &states);
  return states;
}

}  // namespace p4d
