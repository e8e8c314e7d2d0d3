<!-- P4D sample scene 1: the demo arm picks a textured cube from the table and places it behind a crate, so that
     the cube is occluded from the front camera and then seen again by the others (occlusion and disocclusion).
     World: z up, metres, table top at z = 0. Three fixed cameras. Motion: tabletop_pick_motion.yaml. -->
<mujoco model="tabletop_pick">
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
    <texture name="cube" type="cube" builtin="checker" width="64" height="64" rgb1="0.1 0.5 0.9"
             rgb2="0.9 0.9 0.2" mark="random" random="0.1" markrgb="0.9 0.1 0.1"/>
    <material name="cube" texture="cube"/>
    <texture name="crate" type="cube" builtin="checker" width="64" height="64" rgb1="0.3 0.6 0.3"
             rgb2="0.2 0.45 0.2" mark="random" random="0.1" markrgb="0.9 0.9 0.9"/>
    <material name="crate" texture="crate"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="0.3 0.2 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor"/>
    <geom name="table_top" type="box" pos="0 0 -0.02" size="0.6 0.45 0.02" material="wood"/>
    <geom name="table_leg" type="cylinder" pos="0 0 -0.39" size="0.06 0.35" material="robot_dark"/>
    <include file="robot_body.xml"/>
    <body name="cube" pos="0.05 -0.2 0.025">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.025 0.025 0.025" material="cube"/>
    </body>
    <body name="crate" pos="0.05 0.15 0.09">
      <freejoint name="crate"/>
      <geom name="crate" type="box" size="0.06 0.06 0.09" material="crate"/>
    </body>
    <camera name="front" pos="1.0 0 0.6" xyaxes="0 1 0 -0.4640 0 0.8858" fovy="50"/>
    <camera name="left" pos="0.25 -0.95 0.55" xyaxes="0.9536 0.3011 0 -0.1351 0.4277 0.8938" fovy="50"/>
    <camera name="right" pos="0.3 0.9 0.65" xyaxes="-0.9320 0.3624 0 -0.1913 -0.4919 0.8494" fovy="50"/>
  </worldbody>
</mujoco>
