format_version: 1
values:
  - {value: 2, body: robot_base, label: robot}
  - {value: 3, body: column, label: robot}
  - {value: 4, body: carriage, label: robot}
  - {value: 5, body: arm, label: robot}
  - {value: 6, body: wrist, label: robot}
  - {value: 7, body: gripper, label: robot}
  - {value: 8, body: finger_left, label: robot}
  - {value: 9, body: finger_right, label: robot}
  - {value: 10, body: cube, label: object}
  - {value: 11, body: crate, label: object}
