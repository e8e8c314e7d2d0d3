# Scripted pick and stack for held_out_stack.xml (docs/formats.md, "Motion script"). Base at (-0.4, 0):
# can at (0.0, 0.2) -> base yaw 0.4636, reach 0.1972; block top centre (-0.05, -0.22) -> yaw -0.5608,
# reach 0.1634; the can is set down on the block (centre z 0.10: lift 0.10). The wrist cancels the yaw.
format_version: 1
fps: 20
duration_s: 3.0
keyframes:
  - {t: 0.00, joints: {base_yaw: 0.0,     lift: 0.28, reach: 0.05,   wrist_yaw: 0.0,     finger_left: 0.0,   finger_right: 0.0}}
  - {t: 0.65, joints: {base_yaw: 0.4636,  lift: 0.28, reach: 0.1972, wrist_yaw: -0.4636, finger_left: 0.0,   finger_right: 0.0}}
  - {t: 0.95, joints: {base_yaw: 0.4636,  lift: 0.04, reach: 0.1972, wrist_yaw: -0.4636, finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.10, joints: {base_yaw: 0.4636,  lift: 0.04, reach: 0.1972, wrist_yaw: -0.4636, finger_left: 0.019, finger_right: 0.019}}
  - {t: 1.40, joints: {base_yaw: 0.4636,  lift: 0.26, reach: 0.1972, wrist_yaw: -0.4636, finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.20, joints: {base_yaw: -0.5608, lift: 0.26, reach: 0.1634, wrist_yaw: 0.5608,  finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.50, joints: {base_yaw: -0.5608, lift: 0.10, reach: 0.1634, wrist_yaw: 0.5608,  finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.65, joints: {base_yaw: -0.5608, lift: 0.10, reach: 0.1634, wrist_yaw: 0.5608,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 3.00, joints: {base_yaw: -0.5608, lift: 0.25, reach: 0.05,   wrist_yaw: 0.5608,  finger_left: 0.0,   finger_right: 0.0}}
grasps:
  - {body: can, gripper: gripper, from_s: 1.10, to_s: 2.65}
