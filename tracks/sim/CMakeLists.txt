# Simulation ground truth: MuJoCo models, motion scripts, headless rendering to episodes, surface sampling and
# replay, the robot's kinematics (MuJoCo, EGL, tinyxml2, HDF5 for robomimic demos, OpenCV; PRIVATE).
add_library(p4d_sim
  robot_kinematics.cc
  sim_demos.cc
  sim_episode.cc
  sim_model.cc
  sim_render.cc
  sim_script.cc
  sim_task.cc
  sim_tracks.cc
)
target_link_libraries(p4d_sim
  PUBLIC p4d_tracks
  PRIVATE p4d_warnings p4d_hdf5 mujoco::mujoco OpenGL::EGL tinyxml2::tinyxml2 ${OpenCV_LIBS})
target_include_directories(p4d_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

p4d_add_test(sim_test SOURCES sim_model_test.cc sim_script_test.cc sim_episode_test.cc sim_task_test.cc LIBS p4d_sim p4d_hdf5)
