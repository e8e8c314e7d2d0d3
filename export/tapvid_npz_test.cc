#include "export/tapvid_npz.h"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "geometry/episode.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

using testing::Sample;

TEST(TapvidNpz, RoundTripsThroughTheCameraFrame) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  const Tracks tracks = ReadTracks((Sample("synthetic_tabletop") / "gt_tracks.h5").string());
  const RigCamera& camera = episode.rig.cameras[1];  // the camera with lens distortion
  const fs::path path = testing::TempDir() / "tracks.npz";
  WriteTapvidNpz(tracks, camera, episode.frames, path.string());
  const Tracks back = ReadTapvidNpz(path.string(), camera, episode.frames);
  ASSERT_EQ(back.num_frames, tracks.num_frames);
  ASSERT_EQ(back.num_points, tracks.num_points);
  double max_error = 0;
  int visible_in_cam1 = 0;
  for (int t = 0; t < tracks.num_frames; ++t) {
    for (int n = 0; n < tracks.num_points; ++n) {
      max_error = std::max(max_error, static_cast<double>((back.point(t, n) - tracks.point(t, n)).norm()));
      const bool expected = tracks.is_visible_in(1, t, n);
      ASSERT_EQ(back.is_visible(t, n), expected);
      visible_in_cam1 += expected;
    }
  }
  EXPECT_LT(max_error, 1e-6);
  EXPECT_GT(visible_in_cam1, 100);
  EXPECT_EQ(back.query_frame, tracks.query_frame);
}

TEST(TapvidNpz, RejectsFilesThatAreNotNpz) {
  const Episode episode = OpenEpisode(Sample("synthetic_tabletop").string());
  const fs::path path = testing::TempDir() / "junk.npz";
  testing::WriteText(path, "not a zip archive");
  EXPECT_INPUT_ERROR(ReadTapvidNpz(path.string(), episode.rig.cameras[0], episode.frames), "junk.npz: file");
}

}  // namespace
}  // namespace p4d
