# End-to-end CLI and regression tests on samples/: one CTest entry per script (each prints "ok/FAIL/SKIP NAME" per
# check and "N passed, N failed, N skipped"; tests/lib.sh), with its time limit in seconds.
foreach(script_and_timeout cli:300 simulate:600 calibrate:300 train:300 annotate:300 segment:600)
  string(REPLACE ":" ";" parts ${script_and_timeout})
  list(GET parts 0 script)
  list(GET parts 1 timeout_s)
  add_test(NAME ${script}_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}_test.sh $<TARGET_FILE:p4d>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${script}_end_to_end PROPERTIES TIMEOUT ${timeout_s})
endforeach()

# Each room links only the heavy libraries it uses (docs/architecture.md); reads the Ninja build's link lines.
if(CMAKE_GENERATOR STREQUAL "Ninja")
  add_test(NAME link_lines COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_lines_test.sh ${CMAKE_MAKE_PROGRAM}
           ${CMAKE_BINARY_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
