<!-- Unit-test scene for the motion script: a gripper on x / z slides, a free cube, a drawer on an x slide and a
     door on a z hinge. -->
<mujoco model="gripper_drawer">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1" rgba=".5 .5 .5 1"/>
    <body name="gripper" pos="0 0 0.3">
      <joint name="gx" type="slide" axis="1 0 0"/>
      <joint name="gz" type="slide" axis="0 0 1"/>
      <geom type="box" size="0.02 0.02 0.02" rgba="1 1 0 1"/>
      <!-- A wrist camera: it moves with the gripper, looking down and ahead. -->
      <camera name="wrist" pos="-0.1 -0.3 0.2" xyaxes="1 0 0 0 0.6 0.8" fovy="70"/>
    </body>
    <body name="cube" pos="0.2 0 0.025">
      <freejoint/>
      <geom type="box" size="0.025 0.025 0.025" rgba="1 0 0 1"/>
    </body>
    <body name="drawer" pos="-0.3 0 0.1">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.05 0.1 0.03" rgba="0 0 1 1"/>
    </body>
    <body name="door" pos="0 0.5 0.1">
      <joint name="hinge" type="hinge" axis="0 0 1"/>
      <geom type="box" size="0.2 0.01 0.1" pos="0.2 0 0" rgba="0 1 0 1"/>
    </body>
    <camera name="front" pos="0 -1.5 0.5" xyaxes="1 0 0 0 0.316 0.949"/>
  </worldbody>
</mujoco>
