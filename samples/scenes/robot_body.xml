<!-- The P4D demo arm: a cylindrical-coordinates manipulator (base yaw, vertical lift, radial reach, wrist yaw,
     two parallel fingers), built from primitives and two meshes. Included inside <worldbody>; the robot is the
     subtree of body "robot_base". Kinematics: gripper z = 0.04 + lift; gripper xy = base + R(yaw) (reach + 0.25, 0);
     the fingers close along the gripper's y axis (0 = open, 0.04 = closed on a 1 cm part). -->
<mujocoinclude>
  <body name="robot_base" pos="-0.4 0 0">
    <geom name="base_cover" type="mesh" mesh="base_cover" material="robot_dark"/>
    <body name="column" pos="0 0 0.06">
      <joint name="base_yaw" type="hinge" axis="0 0 1" range="-3 3"/>
      <geom name="column" type="cylinder" size="0.035 0.25" pos="0 0 0.25" material="robot_paint"/>
      <geom name="column_cap" type="sphere" size="0.04" pos="0 0 0.5" material="robot_dark"/>
      <body name="carriage" pos="0 0 0.05">
        <joint name="lift" type="slide" axis="0 0 1" range="0 0.45"/>
        <geom name="carriage" type="box" size="0.05 0.05 0.04" material="robot_dark"/>
        <body name="arm" pos="0 0 0">
          <joint name="reach" type="slide" axis="1 0 0" range="0 0.3"/>
          <geom name="beam" type="box" size="0.15 0.018 0.018" pos="0.1 0 0" material="robot_paint"/>
          <body name="wrist" pos="0.25 0 0">
            <joint name="wrist_yaw" type="hinge" axis="0 0 1" range="-3 3"/>
            <geom name="wrist_housing" type="mesh" mesh="wrist_housing" pos="0 0 -0.03" material="robot_dark"/>
            <geom name="wrist_pin" type="capsule" size="0.012 0.015" pos="0 0 -0.055" material="robot_paint"/>
            <body name="gripper" pos="0 0 -0.07">
              <geom name="palm" type="box" size="0.02 0.06 0.01" material="robot_paint"/>
              <body name="finger_left" pos="0 0.05 -0.04">
                <joint name="finger_left" type="slide" axis="0 -1 0" range="0 0.04"/>
                <geom name="finger_left" type="box" size="0.012 0.006 0.03" material="robot_dark"/>
              </body>
              <body name="finger_right" pos="0 -0.05 -0.04">
                <joint name="finger_right" type="slide" axis="0 1 0" range="0 0.04"/>
                <geom name="finger_right" type="box" size="0.012 0.006 0.03" material="robot_dark"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujocoinclude>
