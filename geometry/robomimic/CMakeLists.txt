# robomimic HDF5 demos as episodes (FILE.hdf5#demo_N): its own room so that geometry links no HDF5.
add_library(p4d_robomimic robomimic_episode.cc)
target_link_libraries(p4d_robomimic PUBLIC p4d_geometry PRIVATE p4d_warnings p4d_hdf5 nlohmann_json::nlohmann_json)
p4d_add_test(robomimic_episode_test SOURCES robomimic_episode_test.cc LIBS p4d_robomimic p4d_hdf5)
