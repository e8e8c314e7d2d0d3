add_library(p4d_tracks
  tracks.cc
  flow_baseline.cc
  tracks_io.cc
  tracker.cc
  robot_kinematics.cc
  neighbour_graph.cc
  metrics.cc
  sim_episode.cc
  sim_model.cc
  sim_render.cc
  sim_script.cc
  sim_tracks.cc
)
target_link_libraries(p4d_tracks
  PUBLIC p4d_geometry
  PRIVATE p4d_warnings p4d_hdf5 mujoco::mujoco OpenGL::EGL tinyxml2::tinyxml2 ${OpenCV_LIBS} CGAL::CGAL)
target_include_directories(p4d_tracks SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

p4d_add_test(tracks_test SOURCES tracks_test.cc tracks_io_test.cc metrics_test.cc tracker_test.cc neighbour_graph_test.cc
  LIBS p4d_tracks)
p4d_add_test(sim_test SOURCES sim_model_test.cc sim_script_test.cc sim_episode_test.cc LIBS p4d_tracks p4d_hdf5)
