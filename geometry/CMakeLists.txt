# Cameras, rigs, episodes, images, masks.yaml: the base every stage builds on (OpenCV, libjpeg, yaml-cpp and liblz4
# for the frame cache, PRIVATE).
pkg_check_modules(GEOMETRY_LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(p4d_geometry
  camera.cc
  depth_noise.cc
  episode.cc
  frame_cache.cc
  read_ahead.cc
  image.cc
  rig.cc
  rigid.cc
  masks_file.cc
  sensor_fit.cc
)
target_link_libraries(p4d_geometry
  PUBLIC p4d_core Eigen3::Eigen
  PRIVATE p4d_warnings ${OpenCV_LIBS} JPEG::JPEG yaml-cpp PkgConfig::GEOMETRY_LZ4)
target_include_directories(p4d_geometry SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The analytic scene (geometry/synthetic/synthetic_scene.h) is the test fixture of episodes.
p4d_add_test(geometry_test
  SOURCES camera_test.cc depth_noise_test.cc rig_test.cc episode_test.cc masks_file_test.cc image_test.cc
    frame_name_test.cc frame_cache_test.cc
  LIBS p4d_geometry p4d_synthetic)
if(TARGET geometry_test)  # image_test.cc compares the JPEG decoder with OpenCV's
  target_include_directories(geometry_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(geometry_test PRIVATE ${OpenCV_LIBS})
endif()

add_subdirectory(lift)
add_subdirectory(robomimic)
add_subdirectory(rosbag2)
add_subdirectory(rosbag)
add_subdirectory(segment)
add_subdirectory(synthetic)
