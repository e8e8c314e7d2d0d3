# The analytic ray-cast scene with exact answers (`p4d synth`, tests, benchmarks): geometry only, so that the
# geometry and segmentation tests take it as their fixture without pulling in MuJoCo.
add_library(p4d_synthetic
  synthetic_scene.cc
)
target_link_libraries(p4d_synthetic
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings)
