#include "core/folder_claim.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

void Claim(const fs::path& folder, const std::string& fingerprint) {
  ClaimFolder(folder.string(), ".p4d_test", fingerprint, "a test of other options", "a test folder");
}

TEST(ClaimFolder, AnEmptyFolderGetsTheMarkerTheSameFingerprintResumes) {
  const fs::path dir = testing::TempDir();
  Claim(dir, "options 1\n");
  EXPECT_EQ(ReadFileToString((dir / ".p4d_test").string()), "options 1\n");
  EXPECT_EQ(ReadMarker((dir / ".p4d_test").string(), "options 1\n"), MarkerState::kSame);
  testing::WriteText(dir / "frame.png", "written by the first run");
  Claim(dir, "options 1\n");  // resumes
  fs::remove_all(dir);
}

TEST(ClaimFolder, AnotherFingerprintIsRefused) {
  const fs::path dir = testing::TempDir();
  Claim(dir, "options 1\n");
  EXPECT_EQ(ReadMarker((dir / ".p4d_test").string(), "options 2\n"), MarkerState::kOther);
  EXPECT_INPUT_ERROR(Claim(dir, "options 2\n"), ": holds a test of other options (" + (dir / ".p4d_test").string() +
                                                    "); remove the folder or choose another");
  fs::remove_all(dir);
}

TEST(ClaimFolder, FilesWithoutAMarkerAreRefused) {
  const fs::path dir = testing::TempDir();
  testing::WriteText(dir / "notes.txt", "not ours");
  EXPECT_EQ(ReadMarker((dir / ".p4d_test").string(), "x"), MarkerState::kAbsent);
  EXPECT_INPUT_ERROR(Claim(dir, "options 1\n"), ": not empty and not a test folder; choose an empty or new folder");
  EXPECT_FALSE(fs::exists(dir / ".p4d_test"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace p4d
