<!-- Assets of the P4D demo arm (robot_body.xml): included inside <asset>. No third-party files: textures are
     MuJoCo builtins with random marks (so optical flow has texture to hold on to), meshes are inline vertices. -->
<mujocoinclude>
  <texture name="robot_paint" type="2d" builtin="checker" width="128" height="128" rgb1="0.85 0.45 0.1"
           rgb2="0.75 0.38 0.08" mark="random" random="0.08" markrgb="0.2 0.1 0.0"/>
  <material name="robot_paint" texture="robot_paint" texrepeat="3 3" specular="0.2"/>
  <texture name="robot_dark" type="2d" builtin="checker" width="128" height="128" rgb1="0.25 0.25 0.28"
           rgb2="0.18 0.18 0.2" mark="random" random="0.1" markrgb="0.7 0.7 0.7"/>
  <material name="robot_dark" texture="robot_dark" texrepeat="2 2" specular="0.3"/>
  <!-- A hexagonal wrist housing and a truncated-pyramid base cover (convex hulls of the vertices). -->
  <mesh name="wrist_housing" vertex="0.035 0 0.02  0.0175 0.0303 0.02  -0.0175 0.0303 0.02  -0.035 0 0.02
                                     -0.0175 -0.0303 0.02  0.0175 -0.0303 0.02
                                     0.035 0 -0.02  0.0175 0.0303 -0.02  -0.0175 0.0303 -0.02  -0.035 0 -0.02
                                     -0.0175 -0.0303 -0.02  0.0175 -0.0303 -0.02"/>
  <mesh name="base_cover" vertex="0.09 0.09 0  -0.09 0.09 0  -0.09 -0.09 0  0.09 -0.09 0
                                  0.06 0.06 0.06  -0.06 0.06 0.06  -0.06 -0.06 0.06  0.06 -0.06 0.06"/>
</mujocoinclude>
