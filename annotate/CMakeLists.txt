add_library(p4d_cli STATIC
  annotate_command.cc
  batch_command.cc
  batch_plan.cc
  bench_command.cc
  calibrate_command.cc
  eval_command.cc
  gt_command.cc
  import_command.cc
  sensor_command.cc
  cli_common.cc
  export_command.cc
  info_command.cc
  intrinsics_command.cc
  lift_command.cc
  segment_command.cc
  simulate_command.cc
  synth_command.cc
  track_command.cc
  train_command.cc
  rollout_command.cc
  view_command.cc
  target_command.cc
)
target_link_libraries(p4d_cli
  PUBLIC p4d_robomimic p4d_rosbag p4d_export p4d_calib p4d_lift p4d_segment p4d_sim p4d_synthetic p4d_tracker nlohmann_json::nlohmann_json
  PRIVATE p4d_warnings p4d_hdf5 CLI11::CLI11 fmt::fmt benchmark::benchmark ${OpenCV_LIBS})
target_include_directories(p4d_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Every command includes CLI11, fmt and nlohmann-json: unity batches (P4D_UNITY_BATCH, CMakeLists.txt).
target_compile_definitions(p4d_cli PRIVATE P4D_VIEWER_BUNDLE="${P4D_VIEWER_BUNDLE}")
set_target_properties(p4d_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${P4D_UNITY_BATCH})

# The commands that need libtorch (train, windows, rollout, bench train; annotate/commands.h) run in p4d-train, a
# program beside p4d that p4d runs in their place: every other command starts without loading libtorch. Both
# register every command (p4d_cli); their Run functions are torch_commands.cc here, torch_forward.cc in p4d.
add_executable(p4d-train main.cc torch_commands.cc)
target_link_libraries(p4d-train PRIVATE p4d_cli p4d_train p4d_rollout CLI11::CLI11 fmt::fmt p4d_warnings)

add_executable(p4d main.cc torch_forward.cc)
target_link_libraries(p4d PRIVATE p4d_cli CLI11::CLI11 p4d_warnings)
add_dependencies(p4d p4d-train)  # p4d runs it for the torch commands
if(TARGET p4d_viewer)
  add_dependencies(p4d p4d_viewer)
endif()

p4d_add_test(batch_plan_test SOURCES batch_plan_test.cc torch_forward.cc LIBS p4d_cli p4d_hdf5)
