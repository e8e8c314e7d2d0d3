# libFuzzer harnesses of the readers (P4D_FUZZ=ON with clang; scripts/sanitize.sh builds and runs them). Each
# harness links only the library of its reader. CTest runs every harness once over its corpus (fuzz/corpus/NAME:
# seed inputs and the inputs of every crash found, kept as regression inputs); scripts/sanitize.sh fuzzes each for
# a while from those corpora plus seeds made from the samples.
set(P4D_FUZZERS
  rig_yaml:p4d_geometry intrinsics:p4d_geometry pose_file:p4d_geometry masks_yaml:p4d_geometry
  tum_lists:p4d_geometry image:p4d_geometry query_csv:p4d_tracker npz:p4d_export tracks_h5:p4d_tracks
  mcap:p4d_rosbag2)
foreach(entry ${P4D_FUZZERS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 library)
  add_executable(${name}_fuzz ${name}_fuzz.cc)
  target_link_libraries(${name}_fuzz PRIVATE ${library} p4d_warnings)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  if(P4D_BUILD_TESTS)
    # -runs=0 over a corpus folder: every input once, then stop (a crash fails the test).
    # The harness's work folder (fuzz_util.h) goes under the build folder, not /tmp.
    add_test(NAME fuzz.${name}.corpus COMMAND ${name}_fuzz -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
    set_tests_properties(fuzz.${name}.corpus PROPERTIES ENVIRONMENT TMPDIR=${CMAKE_CURRENT_BINARY_DIR}/tmp)
  endif()
endforeach()
target_link_libraries(npz_fuzz PRIVATE PkgConfig::LIBZIP)
target_link_libraries(tracks_h5_fuzz PRIVATE p4d_hdf5)
