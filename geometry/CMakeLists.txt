# Cameras, rigs, episodes, images, masks.yaml: the base every stage builds on (OpenCV, yaml-cpp and HDF5 for
# robomimic episodes, PRIVATE).
add_library(p4d_geometry
  camera.cc
  depth_noise.cc
  episode.cc
  image.cc
  rig.cc
  robomimic_episode.cc
  rigid.cc
  masks_file.cc
  sensor_fit.cc
)
target_link_libraries(p4d_geometry
  PUBLIC p4d_core Eigen3::Eigen
  PRIVATE p4d_warnings p4d_hdf5 nlohmann_json::nlohmann_json ${OpenCV_LIBS} yaml-cpp)
target_include_directories(p4d_geometry SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The analytic scene (tracks/sim/synthetic_scene.h) is the test fixture of episodes.
p4d_add_test(geometry_test
  SOURCES camera_test.cc depth_noise_test.cc rig_test.cc episode_test.cc masks_file_test.cc
  LIBS p4d_geometry p4d_synthetic)

add_subdirectory(lift)
add_subdirectory(segment)
