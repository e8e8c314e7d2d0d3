# End-to-end CLI and regression tests on samples/: one CTest entry per section of each script (`section NAME` in
# the script; tests/lib.sh). An entry is script:section, with +section for each earlier section whose outputs it
# uses; CTest names it script.section, so `ctest -R simulate.track` runs that section alone.
set(P4D_END_TO_END
  cli:help cli:info cli:lift cli:export+lift cli:h5py cli:regenerate cli:resume cli:bad_input cli:real_tum
  simulate:regenerate simulate:scenes simulate:robomimic simulate:eval simulate:track simulate:segment
  simulate:bad_input+regenerate
  calibrate:board calibrate:chessboard calibrate:bad_input
  train:python_windows train:train train:bad_input+train
  annotate:gt_queries annotate:depth_masks annotate:no_masks annotate:moving_cameras annotate:npz annotate:viz
  segment:samples segment:held_out
  batch:folder batch:kill batch:train batch:manifest batch:robomimic batch:replay
  slurm:array slurm:cancel
  view:page view:moving view:annotate
  bad_input:image_empty bad_input:image_huge_header bad_input:frame_name_digits bad_input:rig_huge_size
  bad_input:rig_tiny_focal bad_input:target_huge_drawing bad_input:annotate_output_file
  bad_input:annotate_output_episode bad_input:lift_output_input bad_input:lift_output_input_symlink
  bad_input:intrinsics_output_input bad_input:npz_huge_shape bad_input:tracks_huge_dims bad_input:jpeg_trailing_bytes
  bad_input:options_unknown_key bad_input:options_random_bytes bad_input:camera_name_dotdot
  bad_input:tum_nan_quaternion bad_input:tum_zero_quaternion bad_input:query_pixel_overflow)
foreach(entry ${P4D_END_TO_END})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 script)
  list(GET parts 1 sections)
  string(REPLACE "+" ";" sections ${sections})
  list(GET sections 0 section)
  list(JOIN sections "|" selected)
  add_test(NAME ${script}.${section}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}_test.sh $<TARGET_FILE:p4d>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${script}.${section} PROPERTIES ENVIRONMENT "P4D_SECTION=${selected}" TIMEOUT 600)
endforeach()

# Each room links only the heavy libraries it uses (docs/architecture.md); reads the Ninja build's link lines.
if(CMAKE_GENERATOR STREQUAL "Ninja")
  add_test(NAME link_lines COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_lines_test.sh ${CMAKE_MAKE_PROGRAM}
           ${CMAKE_BINARY_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# Writes robomimic-layout HDF5 demos from the samples for the tests (tests/annotate_test.sh, section robomimic).
if(P4D_BUILD_TESTS)
  add_executable(make_robomimic_file make_robomimic_file.cc)
  target_link_libraries(make_robomimic_file PRIVATE p4d_geometry p4d_hdf5 nlohmann_json::nlohmann_json p4d_warnings)
  # Screenshot statistics for the viewer's browser test (tests/view_test.sh).
  add_executable(image_compare image_compare.cc)
  target_link_libraries(image_compare PRIVATE ${OpenCV_LIBS} p4d_warnings)
  target_include_directories(image_compare SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
