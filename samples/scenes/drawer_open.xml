<!-- P4D sample scene 2: the demo arm pulls a drawer open; a textured ball inside the drawer comes into view as it
     opens (disocclusion), and the drawer's front hides part of the cabinet floor. The drawer is an articulated
     body (slide joint "drawer"), so its points are labelled "object". Motion: drawer_open_motion.yaml. -->
<mujoco model="drawer_open">
  <compiler angle="radian" autolimits="true"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="2048"/>
    <map znear="0.01" zfar="50"/>
  </visual>
  <asset>
    <include file="robot_assets.xml"/>
    <texture name="wood" type="2d" builtin="checker" width="256" height="256" rgb1="0.62 0.48 0.33"
             rgb2="0.55 0.42 0.28" mark="random" random="0.15" markrgb="0.3 0.2 0.1"/>
    <material name="wood" texture="wood" texrepeat="6 5"/>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256" rgb1="0.35 0.37 0.4"
             rgb2="0.25 0.27 0.3" mark="random" random="0.05" markrgb="0.8 0.8 0.8"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <texture name="cabinet" type="2d" builtin="checker" width="128" height="128" rgb1="0.8 0.8 0.75"
             rgb2="0.7 0.7 0.66" mark="random" random="0.1" markrgb="0.3 0.3 0.3"/>
    <material name="cabinet" texture="cabinet" texrepeat="3 3"/>
    <texture name="drawer" type="2d" builtin="checker" width="128" height="128" rgb1="0.2 0.4 0.7"
             rgb2="0.15 0.32 0.6" mark="random" random="0.1" markrgb="0.9 0.9 0.9"/>
    <material name="drawer" texture="drawer" texrepeat="3 3"/>
    <texture name="ball" type="cube" builtin="checker" width="64" height="64" rgb1="0.9 0.2 0.2"
             rgb2="0.95 0.95 0.95" mark="random" random="0.1" markrgb="0.1 0.1 0.1"/>
    <material name="ball" texture="ball"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0.3 0.2 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor"/>
    <geom name="table_top" type="box" pos="0 0 -0.02" size="0.6 0.45 0.02" material="wood"/>
    <geom name="table_leg" type="cylinder" pos="0 0 -0.39" size="0.06 0.35" material="robot_dark"/>
    <include file="robot_body.xml"/>
    <!-- Cabinet: x 0.095..0.42, y -0.14..0.14, z 0..0.22, open towards the robot (-x). -->
    <body name="cabinet" pos="0.2575 0 0">
      <geom name="cabinet_top" type="box" pos="0 0 0.21" size="0.1625 0.14 0.01" material="cabinet"/>
      <geom name="cabinet_bottom" type="box" pos="0 0 0.01" size="0.1625 0.14 0.01" material="cabinet"/>
      <geom name="cabinet_left" type="box" pos="0 0.1325 0.11" size="0.1625 0.0075 0.09" material="cabinet"/>
      <geom name="cabinet_right" type="box" pos="0 -0.1325 0.11" size="0.1625 0.0075 0.09" material="cabinet"/>
      <geom name="cabinet_back" type="box" pos="0.1525 0 0.11" size="0.01 0.125 0.09" material="cabinet"/>
    </body>
    <!-- Drawer: a tray sliding along x; its front plate closes the cabinet at x = 0.085..0.10. -->
    <body name="drawer" pos="0.25 0 0.10">
      <joint name="drawer" type="slide" axis="1 0 0" range="-0.2 0"/>
      <geom name="drawer_front" type="box" pos="-0.1575 0 0.01" size="0.0075 0.124 0.075" material="drawer"/>
      <geom name="drawer_bottom" type="box" pos="0 0 -0.06" size="0.15 0.115 0.005" material="drawer"/>
      <geom name="drawer_left" type="box" pos="0 0.11 -0.02" size="0.15 0.005 0.035" material="drawer"/>
      <geom name="drawer_right" type="box" pos="0 -0.11 -0.02" size="0.15 0.005 0.035" material="drawer"/>
      <geom name="drawer_back" type="box" pos="0.145 0 -0.02" size="0.005 0.105 0.035" material="drawer"/>
      <geom name="handle" type="box" pos="-0.19 0 0.01" size="0.008 0.008 0.03" material="robot_dark"/>
      <geom name="handle_mount" type="cylinder" pos="-0.1735 0 0.01" size="0.004 0.0085" zaxis="1 0 0"
            material="robot_dark"/>
      <body name="ball" pos="0.02 0.03 -0.015">
        <geom name="ball" type="sphere" size="0.04" material="ball"/>
      </body>
    </body>
    <camera name="far_side" pos="-0.15 0.85 0.65" xyaxes="-0.9594 -0.2822 0 0.1488 -0.5060 0.8496" fovy="50"/>
    <camera name="high" pos="-0.35 -0.45 0.95" xyaxes="0.7474 -0.6644 0 0.5421 0.6099 0.5780" fovy="50"/>
    <camera name="side" pos="-0.2 -0.95 0.6" xyaxes="0.9536 -0.3011 0 0.1351 0.4277 0.8938" fovy="50"/>
  </worldbody>
</mujoco>
