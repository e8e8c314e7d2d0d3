# End-to-end CLI and regression tests on samples/ (tests/cli_test.sh prints "N passed, N failed").
add_test(NAME cli_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_end_to_end PROPERTIES TIMEOUT 300)
add_test(NAME simulate_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/simulate_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(simulate_end_to_end PROPERTIES TIMEOUT 600)
add_test(NAME calibrate_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(calibrate_end_to_end PROPERTIES TIMEOUT 300)
add_test(NAME train_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(train_end_to_end PROPERTIES TIMEOUT 300)
add_test(NAME annotate_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/annotate_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(annotate_end_to_end PROPERTIES TIMEOUT 300)
add_test(NAME segment_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/segment_test.sh $<TARGET_FILE:p4d>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(segment_end_to_end PROPERTIES TIMEOUT 600)
# Each room links only the heavy libraries it uses (docs/architecture.md); reads the Ninja build's link lines.
if(CMAKE_GENERATOR STREQUAL "Ninja")
  add_test(NAME link_lines COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_lines_test.sh ${CMAKE_MAKE_PROGRAM}
           ${CMAKE_BINARY_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
