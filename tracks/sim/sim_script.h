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

}  // namespace p4d
