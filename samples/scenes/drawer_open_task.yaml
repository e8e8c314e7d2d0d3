# Drawer opening for drawer_open.xml (docs/formats.md, "Task file"): the drawer starts up to 5 cm open, so a policy
# must see where its handle is; success = the drawer at least 12 cm open (the nominal motion opens it 15 cm).
format_version: 1
motion: drawer_open_motion.yaml
robot_root_body: robot_base
randomise:
  - {joint: drawer, value: [-0.05, 0.0]}
follow:                      # keyframes 2-6 approach, grasp, pull and release the handle
  - {body: drawer, keyframes: [2, 3, 4, 5, 6]}
grasp: {body: drawer, gripper: gripper, fingers: [finger_left, finger_right], closed_at: 0.03,
        point_m: [-0.19, 0.0, 0.01], max_distance_m: 0.06}
success: {joint: drawer, range: [-0.2, -0.12]}
