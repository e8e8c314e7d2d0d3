#include "tracks/sim/sim_task.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tracks/sim/sim_model.h"

namespace p4d {
namespace {

const std::string kPickScene = "samples/scenes/tabletop_pick.xml";
const std::string kPickTask = "samples/scenes/tabletop_pick_task.yaml";

Eigen::Vector3d BodyAt(SimModel* model, const SimStateSequence& states, int frame, const std::string& body) {
  model->SetPositions(&states.qpos[static_cast<size_t>(frame) * states.nq], states.time_s[frame]);
  return model->WorldFromBody(model->FindBody(body)).translation();
}

TEST(SimTask, InitialStatesAreSeededAndInsideTheRanges) {
  const SimTask task = ReadTask(kPickTask);
  auto model = SimModel::Load(kPickScene, {});
  CheckTask(task, *model);
  const std::vector<double> a = RandomInitialState(task, *model, 3), b = RandomInitialState(task, *model, 3);
  const std::vector<double> c = RandomInitialState(task, *model, 4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  model->SetPositions(a.data(), 0);
  const Eigen::Vector3d cube = model->WorldFromBody(model->FindBody("cube")).translation();
  EXPECT_LE(std::abs(cube.x() - 0.05), 0.05 + 1e-12);  // the model's cube is at (0.05, -0.2)
  EXPECT_LE(std::abs(cube.y() + 0.2), 0.05 + 1e-12);
  EXPECT_NEAR(cube.z(), 0.025, 1e-12);
  // The robot starts at the motion's first keyframe (lift 0.30, reach 0.10), as the demonstrations do.
  const std::vector<SimJointInfo> lift_reach = JointInfo(*model, {model->FindJoint("lift"), model->FindJoint("reach")});
  EXPECT_DOUBLE_EQ(a[lift_reach[0].qpos_address], 0.30);
  EXPECT_DOUBLE_EQ(a[lift_reach[1].qpos_address], 0.10);
}

TEST(SimTask, RetargetedDemoGraspsCarriesAndPlacesTheCube) {
  const SimTask task = ReadTask(kPickTask);
  auto model = SimModel::Load(kPickScene, {});
  const std::vector<double> initial = RandomInitialState(task, *model, 11);
  double ik_error_m = 1;
  const SimStateSequence states = RunTaskDemo(task, model.get(), initial, &ik_error_m);
  EXPECT_LT(ik_error_m, 1e-9);
  ASSERT_EQ(states.size(), 60);
  double measure = 0;
  std::vector<double> first(states.qpos.begin(), states.qpos.begin() + states.nq);
  model->SetPositions(first.data(), 0);
  EXPECT_FALSE(TaskSucceeded(task, *model, first, &measure));
  EXPECT_GT(measure, 0.1);
  // Lifted while held (1.45-2.25 s of the motion: frames 29-45), then at the goal behind the crate.
  EXPECT_GT(BodyAt(model.get(), states, 37, "cube").z(), 0.2);
  std::vector<double> last(states.qpos.end() - states.nq, states.qpos.end());
  model->SetPositions(last.data(), states.time_s.back());
  EXPECT_TRUE(TaskSucceeded(task, *model, last, &measure));
  EXPECT_LT(measure, 0.01);
}

TEST(SimTask, GraspRuleNeedsClosedFingersNearTheGraspPoint) {
  const SimTask task = ReadTask(kPickTask);
  auto model = SimModel::Load(kPickScene, {});
  std::vector<double> qpos = RandomInitialState(task, *model, 0);
  SimGraspRule rule(task, *model);
  const int finger_left = model->FindJoint("finger_left");
  ASSERT_GE(finger_left, 0);
  // Fingers closed far from the cube (the arm at its model pose): no grasp.
  std::vector<SimJointInfo> fingers = JointInfo(*model, {finger_left, model->FindJoint("finger_right")});
  for (const SimJointInfo& f : fingers) qpos[f.qpos_address] = 0.019;
  rule.Update(model.get(), &qpos, 0);
  EXPECT_FALSE(rule.holding());
  EXPECT_EQ(rule.grasps_started(), 0);
}

}  // namespace
}  // namespace p4d
