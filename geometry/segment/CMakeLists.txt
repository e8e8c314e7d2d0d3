# Segmentation (`p4d segment`): foreground, table plane, instances, known bodies. The only room that links PCL and
# OctoMap.
add_library(p4d_segment
  moving_background.cc
  segment.cc
)
target_link_libraries(p4d_segment
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings ${OpenCV_LIBS} p4d_pcl ${OCTOMAP_LIBRARIES})
target_include_directories(p4d_segment SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

p4d_add_test(segment_test SOURCES segment_test.cc LIBS p4d_segment p4d_synthetic)
