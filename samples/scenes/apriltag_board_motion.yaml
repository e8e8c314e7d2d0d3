# Board motion for apriltag_board.xml (docs/formats.md, "Motion script"): the board turns and tilts through
# poses at different depths and image positions, seen by all three cameras, so that the calibration has views
# of different orientations and covers the images (intrinsics need both).
format_version: 1
fps: 10
duration_s: 6.0
keyframes:
  - {t: 0.0, joints: {board_x: 0.10,  board_y: 0.0,   board_z: 0.0,   board_yaw: 0.0,   board_pitch: 0.0,   board_roll: 0.0}}
  - {t: 0.5, joints: {board_x: 0.15,  board_y: -0.10, board_z: 0.08,  board_yaw: 0.45,  board_pitch: -0.2,  board_roll: 0.1}}
  - {t: 1.0, joints: {board_x: 0.20,  board_y: 0.10,  board_z: 0.08,  board_yaw: -0.35, board_pitch: 0.25,  board_roll: -0.2}}
  - {t: 1.5, joints: {board_x: 0.15,  board_y: 0.10,  board_z: -0.09, board_yaw: -0.1,  board_pitch: -0.35, board_roll: 0.3}}
  - {t: 2.0, joints: {board_x: 0.20,  board_y: -0.10, board_z: -0.09, board_yaw: 0.25,  board_pitch: 0.3,   board_roll: 0.25}}
  - {t: 2.5, joints: {board_x: 0.05,  board_y: -0.06, board_z: 0.0,   board_yaw: 0.5,   board_pitch: 0.1,   board_roll: -0.3}}
  - {t: 3.0, joints: {board_x: 0.25,  board_y: 0.0,   board_z: 0.05,  board_yaw: -0.45, board_pitch: -0.1,  board_roll: 0.0}}
  - {t: 3.5, joints: {board_x: 0.10,  board_y: 0.12,  board_z: 0.0,   board_yaw: 0.2,   board_pitch: 0.4,   board_roll: 0.15}}
  - {t: 4.0, joints: {board_x: 0.18,  board_y: -0.12, board_z: 0.03,  board_yaw: -0.3,  board_pitch: -0.4,  board_roll: -0.15}}
  - {t: 4.5, joints: {board_x: 0.22,  board_y: 0.05,  board_z: -0.1,  board_yaw: 0.35,  board_pitch: 0.2,   board_roll: 0.35}}
  - {t: 5.0, joints: {board_x: 0.12,  board_y: -0.05, board_z: 0.1,   board_yaw: -0.5,  board_pitch: 0.0,   board_roll: -0.35}}
  - {t: 5.5, joints: {board_x: 0.25,  board_y: 0.08,  board_z: 0.06,  board_yaw: 0.1,   board_pitch: -0.3,  board_roll: 0.2}}
  - {t: 6.0, joints: {board_x: 0.08,  board_y: 0.0,   board_z: -0.05, board_yaw: 0.0,   board_pitch: 0.35,  board_roll: 0.0}}
