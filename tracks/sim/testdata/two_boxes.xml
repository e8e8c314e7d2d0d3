<!-- A minimal scene for the simulation unit tests: a static floor box, a free cube, one fixed camera looking down. -->
<mujoco model="two_boxes">
  <compiler angle="degree"/>
  <visual><global offwidth="64" offheight="48"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".2 .3 .4" rgb2=".7 .7 .7" width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="4 4"/>
  </asset>
  <worldbody>
    <geom name="floor" type="box" size="1 1 0.01" pos="0 0 -0.01" material="grid"/>
    <body name="cube" pos="0 0 0.05">
      <freejoint name="cube_joint"/>
      <geom name="cube_geom" type="box" size="0.05 0.05 0.05" rgba="0.9 0.2 0.2 1"/>
    </body>
    <camera name="top" pos="0 0 1" xyaxes="1 0 0 0 1 0" fovy="60"/>
  </worldbody>
</mujoco>
