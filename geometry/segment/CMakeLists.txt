# Segmentation (`p4d segment`): foreground, table plane, instances, known bodies. The only room that links PCL and
# OctoMap. segment.h is the stage; the other headers are its steps, internal to this folder (namespace
# p4d::segment): scene_points (pixels to world points, voxel clouds, one frame's data), fixed_background,
# moving_background, free_space (OctoMap), table_plane, instances (identities over time, rigidity), known_body_masks,
# mask_output.
add_library(p4d_segment
  fixed_background.cc
  free_space.cc
  instances.cc
  known_body_masks.cc
  mask_output.cc
  moving_background.cc
  scene_points.cc
  segment.cc
  table_plane.cc
)
target_link_libraries(p4d_segment
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings ${OpenCV_LIBS} p4d_pcl ${OCTOMAP_LIBRARIES})
target_include_directories(p4d_segment SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

# The steps' tests include their internal headers, hence PCL, OctoMap and OpenCV.
p4d_add_test(segment_test
  SOURCES segment_test.cc scene_points_test.cc fixed_background_test.cc free_space_test.cc table_plane_test.cc
    instances_test.cc known_body_masks_test.cc mask_output_test.cc
  LIBS p4d_segment p4d_synthetic p4d_pcl ${OCTOMAP_LIBRARIES} ${OpenCV_LIBS})
if(TARGET segment_test)
  target_include_directories(segment_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
endif()
