# The minimal Pri4R training core (libtorch, CPU). Torch stays PRIVATE: its headers are in .cc files and in
# train/policy_internal.h only.
add_library(p4d_train
  policy.cc
  train.cc
  train_bench.cc
  windows.cc
)
target_link_libraries(p4d_train
  PUBLIC p4d_tracks nlohmann_json::nlohmann_json
  PRIVATE p4d_warnings p4d_hdf5 ${TORCH_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(p4d_train SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${TORCH_INCLUDE_DIRS})
target_compile_options(p4d_train PRIVATE ${TORCH_CXX_FLAGS})

p4d_add_test(train_test SOURCES windows_test.cc policy_test.cc options_test.cc LIBS p4d_train ${TORCH_LIBRARIES})
add_subdirectory(rollout)
