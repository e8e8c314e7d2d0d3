# Scripted drawer opening for drawer_open.xml (docs/formats.md, "Motion script"). The handle is at x = 0.06,
# z = 0.11: gripper over it with base yaw 0 and reach 0.06 + 0.4 - 0.25 = 0.21, fingers centred at z = 0.11
# (lift 0.11); the fingers close on the 16 mm handle (0.044 - 0.008 = 0.036); pulling to reach 0.06 opens the
# drawer by 0.15 m (the grasp moves the drawer joint by the gripper's displacement along x).
format_version: 1
fps: 20
duration_s: 3.0
keyframes:
  - {t: 0.00, joints: {base_yaw: 0.5, lift: 0.30, reach: 0.05,  wrist_yaw: -0.5, finger_left: 0.0,   finger_right: 0.0}}
  - {t: 0.80, joints: {base_yaw: 0.0, lift: 0.30, reach: 0.10,  wrist_yaw: 0.0,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.10, joints: {base_yaw: 0.0, lift: 0.11, reach: 0.10,  wrist_yaw: 0.0,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.40, joints: {base_yaw: 0.0, lift: 0.11, reach: 0.21 , wrist_yaw: 0.0,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 1.55, joints: {base_yaw: 0.0, lift: 0.11, reach: 0.21 , wrist_yaw: 0.0,  finger_left: 0.036, finger_right: 0.036}}
  - {t: 2.45, joints: {base_yaw: 0.0, lift: 0.11, reach: 0.06 , wrist_yaw: 0.0,  finger_left: 0.036, finger_right: 0.036}}
  - {t: 2.60, joints: {base_yaw: 0.0, lift: 0.11, reach: 0.06 , wrist_yaw: 0.0,  finger_left: 0.0,   finger_right: 0.0}}
  - {t: 3.00, joints: {base_yaw: 0.0, lift: 0.30, reach: 0.05,  wrist_yaw: 0.0,  finger_left: 0.0,   finger_right: 0.0}}
grasps:
  - {body: drawer, gripper: gripper, from_s: 1.55, to_s: 2.45}
