#include "core/atomic_file.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

TEST(AtomicFile, CommitRenamesTemporaryToFinal) {
  const fs::path dir = testing::TempDir();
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
  const fs::path dir = testing::TempDir();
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
  const fs::path dir = testing::TempDir();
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
  EXPECT_INPUT_ERROR(AtomicFile("/nonexistent_p4d_dir/out.txt"),
                     "/nonexistent_p4d_dir/out.txt: output directory: expected an existing directory, found "
                     "'/nonexistent_p4d_dir' missing");
}

// The process id of a child that has exited (and been reaped): no process has it for now.
pid_t DeadPid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  return child;
}

TEST(AtomicFile, RemovesTemporariesOfDeadProcessesOnly) {
  const fs::path dir = testing::TempDir();
  const std::string path = (dir / "tracks.h5").string();
  const std::string prefix = TemporaryPrefix(path);
  const fs::path dead = dir / (prefix + std::to_string(DeadPid()));
  const fs::path alive = dir / (prefix + "1");  // init: always running
  const fs::path other = dir / "tracks.h5.tmp.otherhost.12345";
  for (const fs::path& p : {dead, alive, other}) std::ofstream(p) << "partial";
  WriteFileAtomically(path, "complete");
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(alive));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_EQ(ReadFileToString(path), "complete");
}

TEST(AtomicFile, TemporaryNameOfALongNameFitsNameMax) {
  const fs::path dir = testing::TempDir();
  const std::string name(250, 'b');
  AtomicFile file((dir / name).string());
  EXPECT_LE(fs::path(file.temp_path()).filename().string().size(), 255u);
  std::ofstream(file.temp_path()) << "x";
  file.Commit();
  EXPECT_TRUE(fs::exists(dir / name));
  EXPECT_INPUT_ERROR(AtomicFile((dir / std::string(256, 'c')).string()),
                     "file name: expected at most 255 bytes, found 256");
}

// The names in a folder, sorted.
std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir)) {
    names.push_back(fs::relative(entry.path(), dir).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(OutputRun, FailedRunRemovesWhatItCreatedAndPutsBackWhatItReplaced) {
  const fs::path dir = testing::TempDir();
  WriteFileAtomically((dir / "old.txt").string(), "old");
  WriteFileAtomically((dir / "kept.txt").string(), "kept");
  try {
    OutputRun run;
    WriteFileAtomically((dir / "new.txt").string(), "new");
    WriteFileAtomically((dir / "old.txt").string(), "replaced");
    WriteFileAtomically((dir / "old.txt").string(), "replaced twice");
    CreateOutputFolders((dir / "made" / "deeper").string());
    WriteFileAtomically((dir / "made" / "deeper" / "still.png").string(), "png");
    AtomicFile video((dir / "video.mp4").string(), ".mp4");
    EXPECT_EQ(fs::path(video.temp_path()).extension(), ".mp4");
    std::ofstream(video.temp_path()) << "half a video";
    EXPECT_EQ(ReadFileToString((dir / "old.txt").string()), "replaced twice");
    throw InputError("a later frame is truncated");
  } catch (const InputError&) {
  }
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"kept.txt", "old.txt"}));
  EXPECT_EQ(ReadFileToString((dir / "old.txt").string()), "old");
}

TEST(OutputRun, KeptRunKeepsItsOutputsAndNoCopies) {
  const fs::path dir = testing::TempDir();
  WriteFileAtomically((dir / "old.txt").string(), "old");
  {
    OutputRun run;
    WriteFileAtomically((dir / "old.txt").string(), "new");
    CreateOutputFolders((dir / "made").string());
    fs::create_directories(dir / "staging");
    std::ofstream(dir / "staging" / "mask.png") << "mask";
    CommitFolder((dir / "staging").string(), (dir / "masks").string());
    run.Keep();
  }
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"made", "masks", "masks/mask.png", "old.txt"}));
  EXPECT_EQ(ReadFileToString((dir / "old.txt").string()), "new");
}

TEST(OutputRun, FailedRunRemovesCommittedFolders) {
  const fs::path dir = testing::TempDir();
  try {
    OutputRun run;
    fs::create_directories(dir / "staging");
    std::ofstream(dir / "staging" / "mask.png") << "mask";
    CommitFolder((dir / "staging").string(), (dir / "masks").string());
    throw InputError("the masks file cannot be written");
  } catch (const InputError&) {
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(OutputRun, OneAtATime) {
  OutputRun run;
  EXPECT_THROW(OutputRun(), InternalError);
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
