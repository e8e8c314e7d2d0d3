# Scripted pick and place for tabletop_pick.xml (docs/formats.md, "Motion script"). Every keyframe lists every
# arm joint so each phase moves only what it names. Grasp: cube at (0.05, -0.2) -> base yaw -0.4182, reach 0.2424;
# place at (-0.12, 0.15) behind the crate -> yaw 0.4918, reach 0.0676; the wrist cancels the yaw.
format_version: 1
fps: 20
duration_s: 2.95
keyframes:
  - {t: 0.00, joints: {base_yaw: 0.0,     lift: 0.30,  reach: 0.10,   wrist_yaw: 0.0,     finger_left: 0.0,   finger_right: 0.0}}
  - {t: 0.70, joints: {base_yaw: -0.4182, lift: 0.30,  reach: 0.2424, wrist_yaw: 0.4182,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.00, joints: {base_yaw: -0.4182, lift: 0.025, reach: 0.2424, wrist_yaw: 0.4182,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.15, joints: {base_yaw: -0.4182, lift: 0.025, reach: 0.2424, wrist_yaw: 0.4182,  finger_left: 0.019, finger_right: 0.019}}
  - {t: 1.45, joints: {base_yaw: -0.4182, lift: 0.30,  reach: 0.2424, wrist_yaw: 0.4182,  finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.25, joints: {base_yaw: 0.4918,  lift: 0.30,  reach: 0.0676, wrist_yaw: -0.4918, finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.55, joints: {base_yaw: 0.4918,  lift: 0.025, reach: 0.0676, wrist_yaw: -0.4918, finger_left: 0.019, finger_right: 0.019}}
  - {t: 2.70, joints: {base_yaw: 0.4918,  lift: 0.025, reach: 0.0676, wrist_yaw: -0.4918, finger_left: 0.0,   finger_right: 0.0}}
  - {t: 2.95, joints: {base_yaw: 0.4918,  lift: 0.20,  reach: 0.0676, wrist_yaw: -0.4918, finger_left: 0.0,   finger_right: 0.0}}
grasps:
  - {body: cube, gripper: gripper, from_s: 1.15, to_s: 2.55}
