<!-- P4D sample scene 3: an AprilTag board (apriltag_board.yaml, drawn by `p4d target` into apriltag_board.png)
     moved in front of three fixed cameras, for the calibration tests: the rig file of the rendered episode is
     the exact answer. The board body's frame is the target's board frame (origin at tag 0's top-left black
     corner, x along the columns, y down the rows, z into the board); it hangs from an invisible carrier at
     (0, 0, 0.4) whose six joints (board_x/y/z slides, board_yaw/pitch/roll hinges about the board centre) the
     motion script drives. Motion: apriltag_board_motion.yaml. -->
<mujoco model="apriltag_board">
  <compiler angle="radian" autolimits="true"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <map znear="0.01" zfar="50"/>
    <quality shadowsize="0"/>
  </visual>
  <asset>
    <texture name="board" type="2d" file="apriltag_board.png"/>
    <material name="board" texture="board" specular="0" shininess="0"/>
    <!-- A thin box 0.288 m x 0.236 m x 5 mm in the board frame: the printed face at z = 0 carries the drawing
         edge to edge (texture (0, 0) = the drawing's top-left corner); the back repeats the corners' white. -->
    <mesh name="board" vertex="-0.02 -0.02 0  0.268 -0.02 0  0.268 0.216 0  -0.02 0.216 0
                               -0.02 -0.02 0.005  0.268 -0.02 0.005  0.268 0.216 0.005  -0.02 0.216 0.005"
          texcoord="0 0  1 0  1 1  0 1  0 0  1 0  1 1  0 1"/>
    <texture name="floor" type="2d" builtin="flat" width="16" height="16" rgb1="0.45 0.45 0.48"/>
    <material name="floor" texture="floor"/>
  </asset>
  <worldbody>
    <light name="key" directional="true" pos="1 0 2" dir="-0.6 0 -1" diffuse="0.8 0.8 0.8" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="3 3 0.1" material="floor"/>
    <body name="board_carrier" pos="0 0 0.4">
      <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="board_x" type="slide" axis="1 0 0"/>
      <joint name="board_y" type="slide" axis="0 1 0"/>
      <joint name="board_z" type="slide" axis="0 0 1"/>
      <joint name="board_yaw" type="hinge" axis="0 0 1"/>
      <joint name="board_pitch" type="hinge" axis="0 1 0"/>
      <joint name="board_roll" type="hinge" axis="1 0 0"/>
      <body name="board" pos="0 -0.124 0.098" xyaxes="0 1 0 0 0 -1">
        <geom name="board" type="mesh" mesh="board" material="board"/>
      </body>
    </body>
    <camera name="cam_left" pos="0.7 -0.35 0.55" xyaxes="0.4472 0.8944 0 -0.1684 0.0842 0.9821" fovy="50"/>
    <camera name="cam_centre" pos="0.75 0.02 0.38" xyaxes="-0.0267 0.9996 0 0.0266 0.0007 0.9996" fovy="45"/>
    <camera name="cam_right" pos="0.65 0.38 0.6" xyaxes="-0.5047 0.8633 0 -0.2216 -0.1296 0.9665" fovy="55"/>
  </worldbody>
</mujoco>
