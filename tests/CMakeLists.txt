# End-to-end CLI and regression tests on samples/: one CTest entry per section of each script (`section NAME` in
# the script; tests/lib.sh). An entry is script:section, with +section for each earlier section whose outputs it
# uses; CTest names it script.section, so `ctest -R simulate.track` runs that section alone.
set(P4D_END_TO_END
  cli:help cli:torch_program cli:info cli:lift cli:export+lift cli:h5py cli:regenerate cli:resume cli:bad_input cli:real_tum
  simulate:regenerate simulate:scenes simulate:robomimic simulate:eval simulate:track simulate:segment
  simulate:bad_input+regenerate
  calibrate:board calibrate:chessboard calibrate:aprilgrid calibrate:rotated calibrate:bad_input calibrate:charuco_video
  demos:demos demos:rollout demos:head_experiment demos:bad_input
  train:python_windows train:train train:validation train:python_head train:defaults train:bad_input+train
  annotate:gt_queries annotate:depth_masks annotate:frame_cache annotate:no_masks annotate:moving_cameras annotate:npz annotate:viz
  segment:samples segment:held_out segment:bench
  batch:folder batch:kill batch:train batch:manifest batch:robomimic batch:replay batch:bench
  slurm:array slurm:cancel
  view:page view:long view:moving view:annotate
  interrupt:annotate interrupt:segment interrupt:track interrupt:render interrupt:synth interrupt:calibrate
  interrupt:train interrupt:batch interrupt:demos
  rosbag:ros_aligned rosbag:ros_compressed rosbag:depth_metres rosbag:unaligned rosbag:viewer rosbag:sync
  rosbag:resume rosbag:png_level rosbag:direct rosbag:bad_bags
  rosbag2:mcap rosbag2:db3 rosbag2:realsense4 rosbag2:episode rosbag2:resume rosbag2:splits rosbag2:cut_short
  rosbag2:info rosbag2:npm rosbag2:tum rosbag2:corrupted
  moving_scene:build moving_scene:track+build moving_scene:whole moving_scene:window
  moving_scene:bad_input
  bad_input:image_empty bad_input:image_huge_header bad_input:frame_name_digits bad_input:rig_huge_size
  bad_input:rig_tiny_focal bad_input:target_huge_drawing bad_input:annotate_output_file
  bad_input:annotate_output_episode bad_input:lift_output_input bad_input:lift_output_input_symlink
  bad_input:intrinsics_output_input bad_input:npz_huge_shape bad_input:tracks_huge_dims bad_input:options_unknown_key
  bad_input:options_random_bytes bad_input:camera_name_dotdot bad_input:tum_nan_quaternion
  bad_input:tum_zero_quaternion bad_input:query_pixel_overflow bad_input:jpeg_trailing_bytes
  bad_input:rgb_truncated_png bad_input:rgb_random_bytes bad_input:rgb_16bit bad_input:rgb_wrong_size
  bad_input:jpeg_truncated bad_input:image_symlink_loop bad_input:image_dangling_symlink bad_input:depth_8bit
  bad_input:depth_rgb bad_input:depth_wrong_size bad_input:mask_wrong_size bad_input:mask_rgb
  bad_input:masks_yaml_negative_value bad_input:masks_yaml_version_2 bad_input:masks_yaml_not_mapping
  bad_input:masks_yaml_missing_label bad_input:masks_yaml_unknown_label bad_input:masks_yaml_duplicate_value
  bad_input:masks_yaml_value_too_big bad_input:rig_missing_fx bad_input:rig_fx_string bad_input:rig_not_orthonormal
  bad_input:rig_reflection bad_input:rig_nan_pose bad_input:rig_duplicate_names bad_input:rig_version_2
  bad_input:rig_both_poses bad_input:rig_unknown_key bad_input:rig_symlink_loop bad_input:camera_folder_symlink_loop
  bad_input:episode_symlink_loop bad_input:intrinsics_ros_short_matrix bad_input:intrinsics_rational_model
  bad_input:intrinsics_file_missing bad_input:intrinsics_opencv_truncated bad_input:intrinsics_control_bytes
  bad_input:poses_seven_columns bad_input:poses_nan bad_input:poses_non_unit_quaternion
  bad_input:poses_duplicate_frame bad_input:poses_fewer_rows bad_input:tum_all_files_missing
  bad_input:tum_min_frames_missing_file bad_input:tum_garbage_line bad_input:tum_groundtruth_short_line
  bad_input:tum_rgb_duplicate_timestamp bad_input:tum_groundtruth_duplicate_timestamp bad_input:tum_control_bytes
  bad_input:timestamps_not_monotonic bad_input:tracks_missing_points bad_input:tracks_points_2d
  bad_input:tracks_visible_n_mismatch bad_input:tracks_version_99 bad_input:tracks_version_string
  bad_input:tracks_nan_point bad_input:tracks_duplicate_frame_numbers bad_input:tracks_truncated_file
  bad_input:tracks_h5py_utf8_attributes bad_input:tracks_camera_names_unknown
  bad_input:tracks_frames_not_in_episode_npz bad_input:viz_tracks_frames_not_in_episode
  bad_input:viz_tracks_one_frame bad_input:view_tracks_one_frame bad_input:eval_flow_queries_one_frame
  bad_input:npz_extrinsics_zero bad_input:npz_extrinsics_nan bad_input:npz_missing_visibility bad_input:npz_xyz_int
  bad_input:npz_intrinsics_other_camera bad_input:npz_queries_frame_range bad_input:npz_visibility_shape bad_input:npz_fortran_order
  bad_input:query_missing_column bad_input:query_non_numeric bad_input:query_negative_frame
  bad_input:query_frame_overflow bad_input:query_frame_past_end bad_input:query_unknown_camera
  bad_input:query_header_reordered bad_input:options_wrong_type bad_input:options_out_of_range
  bad_input:options_out_of_range_prefixed bad_input:options_nan bad_input:options_missing_file
  bad_input:batch_annotate_options_unknown_key bad_input:motion_duration_huge bad_input:motion_duration_negative
  bad_input:motion_unknown_key bad_input:motion_keyframe_unknown_key bad_input:motion_fps_zero
  bad_input:target_rows_zero bad_input:target_square_negative bad_input:target_unknown_type
  bad_input:target_unknown_family bad_input:mjcf_malformed bad_input:mjcf_missing_include
  bad_input:robomimic_demo_missing bad_input:robomimic_no_data_group bad_input:robomimic_demo_not_a_number
  bad_input:robomimic_depth_frames_mismatch bad_input:actions_nan bad_input:states_nan
  bad_input:batch_manifest_duplicate_key bad_input:output_name_too_long bad_input:output_name_250
  bad_input:output_readonly_folder bad_input:lift_output_symlink_loop bad_input:segment_output_input
  bad_input:segment_output_in_image_folder bad_input:gt_static_summary_folder_missing
  bad_input:track_output_input bad_input:track_output_queries bad_input:track_output_query_pixels
  bad_input:lift_summary_input bad_input:eval_summary_input bad_input:view_output_input bad_input:target_output_input
  bad_input:simulate_script_output_input bad_input:batch_output_episode bad_input:lift_summary_folder_missing
  bad_input:track_summary_folder_missing bad_input:segment_summary_folder_missing
  bad_input:view_summary_folder_missing bad_input:lift_summary_is_folder bad_input:annotate_missing_query_file
  bad_input:annotate_bad_query_camera bad_input:annotate_masks_episode_without_masks bad_input:train_tracks_count
  bad_input:windows_tracks_count bad_input:train_tracks_file_path bad_input:viz_later_frame_truncated
  bad_input:viz_full_disk bad_input:track_full_disk_tracks bad_input:track_full_disk_summary
  bad_input:info_depth_frames_negative bad_input:jpeg_corrupt_scan bad_input:eval_flow_frames_not_in_episode
  bad_input:eval_moving_frames_not_posed bad_input:view_tracks_frames_not_in_episode
  bad_input:track_queries_frames_not_in_episode bad_input:export_fixed_camera_frames_not_in_episode
  bad_input:rosbag2_truncated_chunk bad_input:rosbag2_crc_mismatch bad_input:rosbag2_unknown_schema
  bad_input:rosbag2_missing_camera_info bad_input:rosbag2_db3_no_topics_table
  house:sections house:facts)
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

# The longest entries (seconds at -j2 on the 2-core machine, 2026-12-24) as CTest costs: a fresh build folder has no
# timing history, and CTest then starts tests in registration order, so these ran last and left one core idle at the
# end. With costs they start first.
set(P4D_TEST_COSTS
  train.defaults:81 simulate.track:68 cli.real_tum:52 batch.robomimic:42
  demos.head_experiment:39 slurm.array:38 interrupt.demos:38 rosbag.bad_bags:32 calibrate.bad_input:32
  calibrate.board:31 segment.held_out:30 rosbag2.corrupted:30 batch.replay:28 interrupt.batch:25 slurm.cancel:22)
foreach(entry ${P4D_TEST_COSTS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 cost)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${cost})
  endif()
endforeach()

# Checks longer than trusting an install needs carry the label "long": the default training's 600 steps (whether
# the defaults learn; train.train's short trainings check that training works) and the head experiment's script
# end to end (demos, four trainings, rollouts, a resumed rerun; demos.demos and demos.rollout check its commands).
# CI runs them (scripts/test_long.sh, from .ci/run); scripts/test.sh leaves them out.
set(P4D_LONG_TESTS train.defaults demos.head_experiment)
foreach(name ${P4D_LONG_TESTS})
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES LABELS long)
  endif()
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
  # Raw RGB-D recordings (ROS 1 bag, ROS 2 MCAP) of an episode's frames for tests/rosbag2_test.sh.
  add_executable(make_raw_recording make_raw_recording.cc)
  target_link_libraries(make_raw_recording PRIVATE p4d_rosbag p4d_geometry p4d_warnings)
  # The independent MCAP writer and reader of tests/rosbag2_test.sh (tests/mcap_check: @mcap/core,
  # @foxglove/rosmsg2-serialization, pinned): npm installs them into the build folder, as the viewer's.
  find_program(P4D_TESTS_NPM npm)
  if(P4D_TESTS_NPM)
    set(mcap_check ${CMAKE_CURRENT_BINARY_DIR}/mcap_check)
    configure_file(mcap_check/package.json ${mcap_check}/package.json COPYONLY)
    configure_file(mcap_check/package-lock.json ${mcap_check}/package-lock.json COPYONLY)
    add_custom_command(
      OUTPUT ${mcap_check}/node_modules/.package-lock.json
      COMMAND ${P4D_TESTS_NPM} ci --no-audit --no-fund --loglevel=error
      WORKING_DIRECTORY ${mcap_check}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mcap_check/package.json ${CMAKE_CURRENT_SOURCE_DIR}/mcap_check/package-lock.json
      COMMENT "npm ci (@mcap/core, @foxglove/rosmsg2-serialization) for tests/rosbag2_test.sh")
    add_custom_target(p4d_mcap_check ALL DEPENDS ${mcap_check}/node_modules/.package-lock.json)
  endif()
  # Screenshot statistics for the viewer's browser test (tests/view_test.sh).
  add_executable(image_compare image_compare.cc)
  target_link_libraries(image_compare PRIVATE ${OpenCV_LIBS} p4d_warnings)
  target_include_directories(image_compare SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
