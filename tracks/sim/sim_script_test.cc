#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_script.h"

namespace p4d {
namespace {

using testing::TempDir;
using testing::WriteText;

const std::string kScriptModel = "tracks/sim/testdata/gripper_drawer.xml";

TEST(MotionScript, KeyframesAreEasedAndHeld) {
  auto model = SimModel::Load(kScriptModel, {});
  SimMotionScript script;
  script.fps = 10;
  script.duration_s = 2;
  script.keyframes = {{0.0, {{"gx", 0.0}}}, {1.0, {{"gx", 0.4}, {"gz", -0.1}}}};
  const SimStateSequence states = RunMotionScript(model.get(), script);
  ASSERT_EQ(states.size(), 21);
  const int gx = 0, gz = 1;  // qpos addresses: the gripper's joints come first
  EXPECT_DOUBLE_EQ(states.qpos[0 * model->nq() + gx], 0.0);
  EXPECT_NEAR(states.qpos[5 * model->nq() + gx], 0.2, 1e-12);  // smoothstep(0.5) = 0.5
  EXPECT_NEAR(states.qpos[2 * model->nq() + gx], 0.4 * (0.04 * 3 - 2 * 0.008), 1e-12);
  EXPECT_DOUBLE_EQ(states.qpos[10 * model->nq() + gx], 0.4);
  EXPECT_DOUBLE_EQ(states.qpos[20 * model->nq() + gx], 0.4);  // held after the last keyframe
  EXPECT_DOUBLE_EQ(states.qpos[0 * model->nq() + gz], -0.1);  // a joint's only keyframe holds everywhere
  // Velocity: backward differences of qpos.
  EXPECT_NEAR(states.qvel[5 * model->nv() + gx],
              (states.qpos[5 * model->nq() + gx] - states.qpos[4 * model->nq() + gx]) * 10, 1e-9);
  EXPECT_DOUBLE_EQ(states.time_s[20], 2.0);
}

TEST(MotionScript, GraspedBodiesFollowTheGripper) {
  auto model = SimModel::Load(kScriptModel, {});
  SimMotionScript script;
  script.fps = 10;
  script.keyframes = {{0.0, {{"gx", 0.2}, {"gz", -0.25}}}, {1.0, {{"gx", 0.2}, {"gz", -0.25}}},
                      {2.0, {{"gx", -0.1}, {"gz", 0.0}}}, {3.0, {{"gx", -0.1}, {"gz", 0.0}}}};
  script.grasps = {{"cube", "gripper", 1.0, 2.0}, {"drawer", "gripper", 1.0, 2.0}};
  const SimStateSequence states = RunMotionScript(model.get(), script);
  const int cube_body = model->FindBody("cube"), gripper = model->FindBody("gripper");
  model->SetState(states, 10);
  const Eigen::Isometry3d start = model->WorldFromBody(gripper).inverse() * model->WorldFromBody(cube_body);
  for (int f : {15, 20}) {
    model->SetState(states, f);
    const Eigen::Isometry3d now = model->WorldFromBody(gripper).inverse() * model->WorldFromBody(cube_body);
    EXPECT_TRUE(now.isApprox(start, 1e-9)) << "frame " << f;
  }
  // Released at t = 2: stays where the gripper left it.
  model->SetState(states, 20);
  const Eigen::Vector3d released = model->WorldFromBody(cube_body).translation();
  model->SetState(states, 30);
  EXPECT_TRUE(model->WorldFromBody(cube_body).translation().isApprox(released, 1e-12));
  EXPECT_NEAR(released.x(), 0.2 - 0.3, 1e-9);
  // The drawer slides by the gripper's x displacement (-0.3); its joint is qpos 9 (after gx, gz, cube's 7).
  EXPECT_NEAR(states.qpos[20 * model->nq() + 9], -0.3, 1e-9);
}

TEST(MotionScript, BadScriptsNameTheField) {
  const auto dir = TempDir();
  WriteText(dir / "a.yaml", "format_version: 1\nfps: 30\nkeyframes:\n  - {t: 1, joints: {gx: 0}}\n  - {t: 0.5, joints: {gx: 1}}\n");
  EXPECT_INPUT_ERROR(ReadMotionScript((dir / "a.yaml").string()), "keyframes[1].t");
  WriteText(dir / "b.yaml", "format_version: 1\nfps: 30\nspeed: 2\nkeyframes: []\n");
  EXPECT_INPUT_ERROR(ReadMotionScript((dir / "b.yaml").string()), "speed");
  WriteText(dir / "c.yaml",
            "format_version: 1\nfps: 30\nkeyframes:\n  - {t: 1, joints: {gx: 0}}\ngrasps:\n  - {body: cube, gripper: "
            "gripper, from_s: 2, to_s: 1}\n");
  EXPECT_INPUT_ERROR(ReadMotionScript((dir / "c.yaml").string()), "grasps[0].to_s");
  WriteText(dir / "d.yaml", "format_version: 1\nfps: 30\nkeyframes:\n  - {t: 1, joints: {elbow: 0}}\n");
  auto model = SimModel::Load(kScriptModel, {});
  EXPECT_INPUT_ERROR(RunMotionScript(model.get(), ReadMotionScript((dir / "d.yaml").string())), "'elbow'");
}

}  // namespace
}  // namespace p4d
