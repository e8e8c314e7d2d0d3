add_library(p4d_core
  atomic_file.cc
  error.cc
  folder_claim.cc
  text_lines.cc
  yaml_fields.cc
)
target_include_directories(p4d_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(p4d_core PUBLIC P4D_VERSION="${PROJECT_VERSION}")
# yaml-cpp is PUBLIC because core/yaml_fields.h (an internal helper for .cc files) exposes YAML::Node.
target_link_libraries(p4d_core PUBLIC yaml-cpp PRIVATE p4d_warnings)

p4d_add_test(core_test SOURCES atomic_file_test.cc error_test.cc folder_claim_test.cc options_test.cc
  LIBS p4d_core nlohmann_json::nlohmann_json)
