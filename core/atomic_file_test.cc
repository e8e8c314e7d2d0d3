#include "core/atomic_file.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("p4d_core_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(AtomicFile, CommitRenamesTemporaryToFinal) {
  const fs::path dir = TempDir("commit");
  const std::string path = (dir / "out.txt").string();
  {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "complete";
    EXPECT_FALSE(fs::exists(path));
    file.Commit();
  }
  EXPECT_EQ(ReadFileToString(path), "complete");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, LeavesNothingWhenNotCommitted) {
  const fs::path dir = TempDir("abort");
  const std::string path = (dir / "out.txt").string();
  try {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "half";
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error&) {
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(AtomicFile, KeepsOldOutputUntilCommit) {
  const fs::path dir = TempDir("keep");
  const std::string path = (dir / "out.txt").string();
  WriteFileAtomically(path, "old");
  {
    AtomicFile file(path);
    std::ofstream(file.temp_path()) << "new";
    EXPECT_EQ(ReadFileToString(path), "old");
  }
  EXPECT_EQ(ReadFileToString(path), "old");
}

TEST(AtomicFile, MissingDirectoryIsInputError) {
  EXPECT_THROW(AtomicFile("/nonexistent_p4d_dir/out.txt"), InputError);
}

TEST(ReadFileToString, MissingFileNamesPath) {
  try {
    ReadFileToString("/nonexistent_p4d_file");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent_p4d_file: file: expected a readable file, found no such file");
  }
}

}  // namespace
}  // namespace p4d
