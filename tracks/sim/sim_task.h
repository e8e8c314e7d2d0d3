// Tasks for policy learning in simulation: randomised initial states, scripted demonstrations retargeted to them,
// a kinematic grasp rule shared by demonstrations and rollouts, and a success test (`p4d simulate demos`,
// `p4d rollout`).
//
// A task file (YAML, docs/formats.md "Task file") names a nominal motion script (sim_script.h) recorded for the
// model's own object poses, and says
//  - randomise: what varies between episodes — a body on a free joint moved by uniform offsets in x, y (metres) and
//    yaw (radians) from its model pose, or a slide / hinge joint set to a uniform value;
//  - follow: which keyframes of the motion move with which body: the gripper's target position at those keyframes
//    is shifted by the body's displacement from its nominal position, and the robot's joints there are found by
//    inverse kinematics (damped Gauss–Newton on the gripper position and heading, finite-difference Jacobian, over
//    the keyframe's joints that move the gripper) starting from the nominal keyframe;
//  - grasp: the kinematic grasp rule — the body starts to follow the gripper (as in sim_script.h) when the mean of
//    the finger joints rises to `closed_at` while the grasp point is within `max_distance_m` of the gripper, and is
//    released when the fingers open below `closed_at` (fingers that close elsewhere and then sweep past the body
//    do not pick it up). Demonstrations use this rule rather than the motion file's
//    timed grasps, so that a policy that closes its fingers where a demonstration did gets the same grasp;
//  - success: a body within `within_m` of a position relative to another body (or of the world origin), or a
//    joint inside a range, checked while nothing is grasped.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_script.h"

namespace p4d {

struct SimTaskRandomisation {
  std::string body;  // a body on a free joint: offsets from its model pose
  std::array<double, 2> x_m = {0, 0}, y_m = {0, 0}, yaw_rad = {0, 0};
  std::string joint;  // or a slide / hinge joint: its value, uniform in value
  std::array<double, 2> value = {0, 0};
};

struct SimTaskFollow {
  std::string body;
  std::vector<int> keyframes;  // indices into the motion's keyframes
};

struct SimTaskGrasp {
  std::string body;                           // the grasped body (free, slide or hinge joint)
  std::string gripper;                        // the body it follows
  std::vector<std::string> fingers;           // finger joints; their mean is the closure
  double closed_at = 0;                       // closure at and above which the fingers hold (joint units)
  std::array<double, 3> point_m = {0, 0, 0};  // the grasp point in the body's frame
  double max_distance_m = 0.05;               // grasp point to gripper origin, at most
};

struct SimTaskSuccess {
  std::string body;         // this body's origin ...
  std::string relative_to;  // ... within within_m of offset_m in this body's frame (empty: the world's)
  std::array<double, 3> offset_m = {0, 0, 0};
  double within_m = 0;
  std::string joint;  // or this joint's value inside range
  std::array<double, 2> range = {0, 0};
};

struct SimTask {
  std::string path;         // the task file
  std::string motion_path;  // the nominal motion (resolved against the task file's folder)
  SimMotionScript motion;
  std::string robot_root_body;  // the robot's subtree (labels, proprio and action joints)
  std::vector<SimTaskRandomisation> randomise;
  std::vector<SimTaskFollow> follow;
  SimTaskGrasp grasp;
  SimTaskSuccess success;
  double rollout_duration_factor = 1.5;  // rollouts run at most this times the motion's duration
};

// Reads a task file and its motion. Throws InputError naming the file and field.
SimTask ReadTask(const std::string& path);
// Checks the task against a model: every body, joint and keyframe named exists and has the joint kind it needs.
void CheckTask(const SimTask& task, const SimModel& model);

// One episode's randomised initial qpos (nq values): the model's qpos0 with the joints of the motion's first keyframe
// (the robot's start pose), changed as `randomise` says, drawn from SplitMix64(seed).
std::vector<double> RandomInitialState(const SimTask& task, const SimModel& model, uint64_t seed);

// The motion retargeted to an initial state: followed keyframes re-solved by inverse kinematics. `max_error_m`
// receives the largest remaining gripper position error over the solved keyframes.
SimMotionScript RetargetMotion(const SimTask& task, SimModel* model, const std::vector<double>& initial_qpos,
                               double* max_error_m);

// The grasp rule, frame by frame: call Update after the robot joints of a frame are set (qpos is changed in place
// when a body is held). Not copyable state of one episode.
class SimGraspRule {
 public:
  SimGraspRule(const SimTask& task, const SimModel& model);
  // Applies the rule to qpos at time t (model positions are set from qpos first and after any change).
  void Update(SimModel* model, std::vector<double>* qpos, double time_s);
  bool holding() const { return holding_; }
  int grasps_started() const { return grasps_started_; }

 private:
  int body_ = -1, gripper_ = -1, joint_ = -1, type_ = -1;
  std::vector<int> finger_addresses_;
  double closed_at_ = 0, max_distance_m_ = 0;
  Eigen::Vector3d point_m_ = Eigen::Vector3d::Zero();
  bool holding_ = false;
  int grasps_started_ = 0;
  double previous_closure_ = HUGE_VAL;  // the first Update is no closing
  GraspFollow follow_;
};

// A demonstration: the retargeted motion run from the initial state with the grasp rule. States at the motion's fps.
// `holding_at_end` (optional) says whether the rule still holds the body at the last frame.
SimStateSequence RunTaskDemo(const SimTask& task, SimModel* model, const std::vector<double>& initial_qpos,
                             double* max_ik_error_m, bool* holding_at_end = nullptr);

// The success test at the model's current positions (SetPositions done by the caller); `measure` receives the
// distance to the goal (metres) or the joint's distance outside its range (0 inside).
bool TaskSucceeded(const SimTask& task, const SimModel& model, const std::vector<double>& qpos, double* measure);

// The robot's one-degree-of-freedom joints (hinge, slide) under `robot_root_body`, in model order: the columns of
// proprio.csv and actions.csv of rendered episodes.
std::vector<int> RobotJoints(const SimModel& model, const std::string& robot_root_body);

// A joint's qpos address and range (±infinity when the model does not limit it).
struct SimJointInfo {
  int qpos_address = 0;
  double lower = 0, upper = 0;
};
std::vector<SimJointInfo> JointInfo(const SimModel& model, const std::vector<int>& joints);

}  // namespace p4d
