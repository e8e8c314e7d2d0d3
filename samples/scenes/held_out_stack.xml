<!-- P4D held-out scene: the demo arm picks a textured can from the table and stacks it on a low block, past a box
     that hides part of the path from one camera. Made after the tracker's options were chosen, with new objects,
     textures, lighting and camera placements, and never used to choose an option: its numbers say how the tracker
     does on a scene it was not tuned on. Not bundled as a sample: tests/segment_test.sh renders it.
     World: z up, metres, table top at z = 0. Three fixed cameras aimed at a static look-at point.
     Motion: held_out_stack_motion.yaml. -->
<mujoco model="held_out_stack">
  <compiler angle="radian" autolimits="true"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="2048"/>
    <map znear="0.01" zfar="50"/>
  </visual>
  <asset>
    <include file="robot_assets.xml"/>
    <texture name="slate" type="2d" builtin="checker" width="256" height="256" rgb1="0.42 0.45 0.5"
             rgb2="0.36 0.38 0.44" mark="random" random="0.2" markrgb="0.85 0.85 0.8"/>
    <material name="slate" texture="slate" texrepeat="7 5"/>
    <texture name="ground" type="2d" builtin="checker" width="256" height="256" rgb1="0.5 0.45 0.35"
             rgb2="0.4 0.35 0.28" mark="random" random="0.05" markrgb="0.1 0.1 0.1"/>
    <material name="ground" texture="ground" texrepeat="6 6"/>
    <texture name="can" type="2d" builtin="checker" width="128" height="128" rgb1="0.85 0.2 0.15"
             rgb2="0.95 0.85 0.8" mark="random" random="0.12" markrgb="0.1 0.1 0.4"/>
    <material name="can" texture="can" texrepeat="3 2"/>
    <texture name="block" type="cube" builtin="checker" width="64" height="64" rgb1="0.2 0.3 0.7"
             rgb2="0.6 0.7 0.9" mark="random" random="0.1" markrgb="1 1 1"/>
    <material name="block" texture="block"/>
    <texture name="box" type="cube" builtin="checker" width="64" height="64" rgb1="0.8 0.6 0.2"
             rgb2="0.6 0.4 0.1" mark="random" random="0.1" markrgb="0.2 0.1 0.0"/>
    <material name="box" texture="box"/>
  </asset>
  <worldbody>
    <light name="key" directional="true" pos="0 0 3" dir="-0.4 0.3 -1" diffuse="0.6 0.6 0.6"/>
    <light name="fill" directional="true" pos="0 0 3" dir="0.5 -0.2 -1" diffuse="0.25 0.25 0.3"/>
    <geom name="ground" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="ground"/>
    <geom name="table_top" type="box" pos="0 0 -0.02" size="0.6 0.45 0.02" material="slate"/>
    <geom name="table_leg" type="box" pos="0 0 -0.39" size="0.05 0.05 0.35" material="robot_dark"/>
    <include file="robot_body.xml"/>
    <body name="can" pos="0.0 0.2 0.04">
      <freejoint name="can"/>
      <geom name="can" type="cylinder" size="0.025 0.04" material="can"/>
    </body>
    <body name="block" pos="-0.05 -0.22 0.03">
      <freejoint name="block"/>
      <geom name="block" type="box" size="0.06 0.06 0.03" material="block"/>
    </body>
    <body name="box" pos="0.18 -0.02 0.07">
      <freejoint name="box"/>
      <geom name="box" type="box" size="0.05 0.08 0.07" material="box"/>
    </body>
    <body name="look_at" pos="-0.05 0 0.08"/>
    <camera name="high" pos="0.35 0.05 1.1" mode="targetbody" target="look_at" fovy="55"/>
    <camera name="near_side" pos="0.75 -0.55 0.3" mode="targetbody" target="look_at" fovy="50"/>
    <camera name="far_side" pos="-0.15 0.85 0.45" mode="targetbody" target="look_at" fovy="50"/>
  </worldbody>
</mujoco>
