# Pick and place for tabletop_pick.xml (docs/formats.md, "Task file"): the cube and the crate start at random
# positions, so a policy must see where they are; success = the cube resting behind the crate (on the robot's side),
# where the nominal motion (tabletop_pick_motion.yaml) places it.
format_version: 1
motion: tabletop_pick_motion.yaml
robot_root_body: robot_base
randomise:
  - {body: cube, x_m: [-0.05, 0.05], y_m: [-0.05, 0.05]}
  - {body: crate, x_m: [-0.03, 0.03], y_m: [-0.03, 0.03]}
follow:                      # keyframes 1-4 reach for the cube, 5-8 place behind the crate
  - {body: cube, keyframes: [1, 2, 3, 4]}
  - {body: crate, keyframes: [5, 6, 7, 8]}
grasp: {body: cube, gripper: gripper, fingers: [finger_left, finger_right], closed_at: 0.015, max_distance_m: 0.06}
success: {body: cube, relative_to: crate, offset_m: [-0.17, 0.0, -0.065], within_m: 0.04}
