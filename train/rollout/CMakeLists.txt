# Closed-loop evaluation of exported policies in MuJoCo (`p4d rollout`): the simulator and libtorch together, so
# that neither the training core nor the simulator links the other (torch, OpenCV PRIVATE).
add_library(p4d_rollout
  rollout.cc
)
target_link_libraries(p4d_rollout
  PUBLIC p4d_sim
  PRIVATE p4d_warnings fmt::fmt ${TORCH_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(p4d_rollout SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${TORCH_INCLUDE_DIRS})
target_compile_options(p4d_rollout PRIVATE ${TORCH_CXX_FLAGS})

p4d_add_test(rollout_test SOURCES rollout_test.cc LIBS p4d_rollout)
