// A scripted controller for authored demonstrations: joint keyframes and kinematic grasps -> a state sequence.
//
// The motion file (YAML, docs/formats.md "Motion script") lists keyframes of joint values (radians for hinges,
// metres for slides) at times in seconds, eased between keyframes with a smoothstep so velocities are zero at
// each keyframe; joints a keyframe does not mention keep their previous value, joints no keyframe mentions keep
// the model's qpos0. Grasps make a body follow another (the gripper) between two times, kinematically:
//  - a body on a free joint keeps the pose relative to the gripper that it had when the grasp began, and stays
//    where it was released;
//  - a body on one slide joint (a drawer) moves along the joint by the gripper's displacement projected on the
//    joint axis; on one hinge joint (a door) it turns by the gripper's angle about the hinge axis.
// qvel is the finite difference of consecutive qpos (mj_differentiatePos), time runs at `fps`.
// This is not a physics simulation: motions are exact and deterministic, which is what ground truth needs.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tracks/sim/sim_model.h"

namespace p4d {

struct SimKeyframe {
  double time_s = 0;
  std::vector<std::pair<std::string, double>> joints;  // joint name -> value (rad or m)
};

struct SimGrasp {
  std::string body;     // the grasped body (on a free, slide or hinge joint)
  std::string gripper;  // the body it follows
  double from_s = 0;
  double to_s = 0;
};

struct SimMotionScript {
  double fps = 30;         // frames per second of the generated states, (0, 1000]
  double duration_s = 0;   // length; 0 = the last keyframe's time
  std::vector<SimKeyframe> keyframes;
  std::vector<SimGrasp> grasps;
};

// Reads the motion file. Throws InputError naming the file and the field (unknown keys, decreasing times,
// a grasp that ends before it starts, ...).
SimMotionScript ReadMotionScript(const std::string& path);

// Generates the states. Throws InputError naming the joint or body that the model lacks, a keyframed joint of a
// grasped body, a grasped body with an unsupported joint, or a keyframed free joint.
SimStateSequence RunMotionScript(SimModel* model, const SimMotionScript& script);

// A kinematic grasp in progress (sim_script.h's rule of how a grasped body follows the gripper): the body's joint
// and what the grasp recorded when it began.
struct GraspFollow {
  int joint = -1;
  int type = -1;  // the joint's MuJoCo type: free, slide or hinge
  Eigen::Isometry3d gripper_from_body = Eigen::Isometry3d::Identity();  // free joints
  Eigen::Vector3d gripper_start = Eigen::Vector3d::Zero();               // slide / hinge
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();                        // world, at the start
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  double q_start = 0;
};
// qvel of `states` from its qpos: backward differences at `fps` (forward for the first state).
void SetFiniteDifferenceVelocities(const SimModel& model, double fps, SimStateSequence* states);
// Begins a grasp of `body` (one free, slide or hinge joint) by `gripper` at the model's current positions.
GraspFollow BeginGraspFollow(const SimModel& model, int body, int gripper, const std::vector<double>& qpos);
// Moves the grasped body's joint in qpos to follow the gripper at the model's current positions.
void ApplyGraspFollow(const GraspFollow& grasp, const SimModel& model, int gripper, std::vector<double>* qpos);

}  // namespace p4d
