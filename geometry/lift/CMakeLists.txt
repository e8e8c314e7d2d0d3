# Lifting RGB-D frames to fused, cropped, voxel-filtered world point clouds (`p4d lift`; PCL's voxel grid, PRIVATE).
add_library(p4d_lift
  lift.cc
)
target_link_libraries(p4d_lift
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings p4d_pcl)

p4d_add_test(lift_test SOURCES lift_test.cc LIBS p4d_lift p4d_synthetic)
