// Helpers for the unit tests (not part of any library).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace p4d::testing {

// A fresh, empty folder under the system temp directory, named after the running test.
inline std::filesystem::path TempDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("p4d_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
                                     std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The source tree: P4D_SOURCE_DIR (CTest sets it), else the working directory (run from the repository root).
inline std::filesystem::path SourceDir() {
  const char* dir = std::getenv("P4D_SOURCE_DIR");
  return dir != nullptr ? std::filesystem::path(dir) : std::filesystem::current_path();
}

// A bundled sample episode (samples/<name>).
inline std::filesystem::path Sample(const std::string& name) { return SourceDir() / "samples" / name; }

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// Runs `statement`, which must throw InputError whose message contains `fragment`.
#define EXPECT_INPUT_ERROR(statement, fragment)                                                   \
  do {                                                                                            \
    try {                                                                                         \
      statement;                                                                                  \
      ADD_FAILURE() << "expected InputError containing '" << (fragment) << "'";                  \
    } catch (const ::p4d::InputError& e) {                                                        \
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << "message: " << e.what(); \
    }                                                                                             \
  } while (0)

// Skips the test when `path` (a file or folder of the real test data in ../shared/data) is absent — unless
// ../shared/data itself is there (as in CI): then the missing data is a failure, not a skip.
#define P4D_SKIP_UNLESS_SHARED(path)                                                             \
  do {                                                                                           \
    if (!std::filesystem::exists(path)) {                                                        \
      if (std::filesystem::exists("../shared/data")) FAIL() << (path) << " is absent although ../shared/data is present"; \
      GTEST_SKIP() << (path) << " is absent (../shared/data is not here)";                      \
    }                                                                                            \
  } while (0)

}  // namespace p4d::testing
