#include "tracks/tracks_io.h"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

Tracks Example(int t = 5, int n = 7) {
  Tracks tracks = Tracks::Zeros(t, n);
  for (size_t i = 0; i < tracks.points.size(); ++i) tracks.points[i] = 0.001f * static_cast<float>(i) - 0.3f;
  for (size_t i = 0; i < tracks.visible.size(); ++i) tracks.visible[i] = i % 3 != 0;
  for (int k = 0; k < n; ++k) {
    tracks.query_frame[k] = k % t;
    tracks.label[k] = static_cast<uint8_t>(k % 4);
  }
  tracks.camera_names = {"front", "side"};
  tracks.visible_per_camera.resize(2 * tracks.visible.size());
  for (size_t i = 0; i < tracks.visible_per_camera.size(); ++i) tracks.visible_per_camera[i] = i % 2;
  for (int k = 0; k < t; ++k) {
    tracks.frame_numbers.push_back(100 + k);
    tracks.timestamps_s.push_back(0.5 + k / 15.0);
  }
  tracks.metadata = {"0.1.0", "p4d track ep -o t.h5", R"({"seed":3})", "format_version: 1\n", "ep"};
  return tracks;
}

TEST(TracksIo, RoundTripKeepsEveryField) {
  const auto path = (testing::TempDir() / "t.h5").string();
  const Tracks tracks = Example();
  WriteTracks(tracks, path);
  const Tracks back = ReadTracks(path);
  EXPECT_EQ(back.num_frames, 5);
  EXPECT_EQ(back.num_points, 7);
  EXPECT_EQ(back.points, tracks.points);
  EXPECT_EQ(back.visible, tracks.visible);
  EXPECT_EQ(back.query_frame, tracks.query_frame);
  EXPECT_EQ(back.label, tracks.label);
  EXPECT_EQ(back.camera_names, tracks.camera_names);
  EXPECT_EQ(back.visible_per_camera, tracks.visible_per_camera);
  EXPECT_EQ(back.frame_numbers, tracks.frame_numbers);
  EXPECT_EQ(back.timestamps_s, tracks.timestamps_s);
  EXPECT_EQ(back.metadata.command_line, tracks.metadata.command_line);
  EXPECT_EQ(back.metadata.options_json, tracks.metadata.options_json);
  EXPECT_EQ(back.metadata.rig_yaml, tracks.metadata.rig_yaml);
  EXPECT_EQ(back.metadata.episode, "ep");
}

TEST(TracksIo, LargeCompressedRoundTripWithoutOptionalFields) {
  const auto path = (testing::TempDir() / "big.h5").string();
  Tracks tracks = Example(90, 1024);
  tracks.camera_names.clear();
  tracks.visible_per_camera.clear();
  tracks.frame_numbers.clear();
  tracks.timestamps_s.clear();
  WriteTracks(tracks, path);
  const Tracks back = ReadTracks(path);
  EXPECT_EQ(back.points, tracks.points);
  EXPECT_TRUE(back.camera_names.empty());
  EXPECT_TRUE(back.frame_numbers.empty());
}

TEST(TracksIo, InvalidTracksAreNotWritten) {
  const auto dir = testing::TempDir();
  Tracks tracks = Example();
  tracks.points[4] = INFINITY;
  EXPECT_INPUT_ERROR(WriteTracks(tracks, (dir / "t.h5").string()), "points: expected finite coordinates, found Inf");
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(TracksIo, MissingAndNonHdf5FilesAreInputErrors) {
  const auto dir = testing::TempDir();
  EXPECT_INPUT_ERROR(ReadTracks((dir / "none.h5").string()), "none.h5: file: expected an existing tracks file");
  WriteFileAtomically((dir / "text.h5").string(), "not hdf5");
  EXPECT_INPUT_ERROR(ReadTracks((dir / "text.h5").string()), "text.h5: file: expected an HDF5 tracks file, found not an HDF5 file");
}

// A full disk (here a file size limit: writes past it fail with EFBIG) is one InputError naming the file and the
// system's reason, and leaves neither the file nor a temporary one (HDF5 builds the file in memory: its own writes
// and closes never fail; tests/bad_input_test.sh checks that nothing is printed). In a child process: the limit must
// not outlive the test.
TEST(TracksIo, FullDiskIsOneInputErrorAndLeavesNothing) {
  const fs::path dir = testing::TempDir();
  const std::string path = (dir / "t.h5").string();
  constexpr rlim_t kLimitBytes = 16 * 1024;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{kLimitBytes, kLimitBytes};
    setrlimit(RLIMIT_FSIZE, &limit);
    constexpr int kInputError = 2, kNoError = 3, kOtherMessage = 4;
    try {
      WriteTracks(Example(90, 1024), path);
    } catch (const InputError& e) {
      _exit(std::string(e.what()) == path + ": output: expected a writable file, found File too large" ? kInputError
                                                                                                       : kOtherMessage);
    }
    _exit(kNoError);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_TRUE(fs::is_empty(dir));
}

}  // namespace
}  // namespace p4d
