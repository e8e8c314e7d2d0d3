add_library(p4d_geometry
  camera.cc
  episode.cc
  image.cc
  lift.cc
  rig.cc
  rigid.cc
  segment.cc
  synthetic_scene.cc
)
target_link_libraries(p4d_geometry
  PUBLIC p4d_core Eigen3::Eigen
  PRIVATE p4d_warnings ${OpenCV_LIBS} yaml-cpp p4d_pcl ${OCTOMAP_LIBRARIES})
target_include_directories(p4d_geometry SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})

p4d_add_test(geometry_test
  SOURCES camera_test.cc rig_test.cc episode_test.cc lift_test.cc segment_test.cc
  LIBS p4d_geometry)
