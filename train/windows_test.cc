#include "train/windows.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"
#include "train/test_sources.h"
#include "tracks/tracks.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace {
namespace fs = std::filesystem;

using testing::PickSource;
using testing::Sample;


// An episode folder that links the synthetic sample's rig and images and holds its own actions and tracks.
fs::path LinkedSynthetic(const fs::path& dir) {
  const fs::path sample = Sample("synthetic_tabletop");
  fs::create_directories(dir);
  for (const char* name : {"cam0", "cam1"}) fs::create_directory_symlink(sample / name, dir / name);
  fs::create_symlink(sample / "rig.yaml", dir / "rig.yaml");
  std::string actions = "# frame, a0, a1\n";
  for (int f = 0; f < 12; ++f) actions += std::to_string(f) + ", " + std::to_string(0.1 * f) + ", 1\n";
  testing::WriteText(dir / "actions.csv", actions);
  fs::copy_file(sample / "gt_tracks.h5", dir / "tracks.h5");
  return dir;
}

TEST(SelectTrackIds, SortedDistinctAndSeeded) {
  std::vector<int32_t> candidates;
  for (int i = 0; i < 100; ++i) candidates.push_back(3 * i);
  const std::vector<int32_t> a = SelectTrackIds(candidates, 10, 7), b = SelectTrackIds(candidates, 10, 7);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, SelectTrackIds(candidates, 10, 8));
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::set<int32_t>(a.begin(), a.end()).size(), 10u);
  for (int32_t id : a) EXPECT_EQ(id % 3, 0);
}

TEST(SelectTrackIds, FewerCandidatesRepeatAfterAll) {
  const std::vector<int32_t> candidates = {4, 9, 11};
  const std::vector<int32_t> ids = SelectTrackIds(candidates, 8, 0);
  ASSERT_EQ(ids.size(), 8u);
  EXPECT_EQ(std::vector<int32_t>(ids.begin(), ids.begin() + 3), candidates);
  for (int32_t id : ids) EXPECT_TRUE(id == 4 || id == 9 || id == 11);
}

TEST(WindowDataset, HiddenPointsCountByDefaultForSimulationGroundTruth) {
  WindowOptions options;
  options.num_points = 64;
  const Tracks tracks = ReadTracks(PickSource().tracks);
  ASSERT_TRUE(tracks.metadata.hidden_positions_exact);  // the sample's gt_tracks.h5 says so
  const WindowDataset counted = WindowDataset::Load({PickSource()}, options, nullptr);
  EXPECT_TRUE(counted.episodes()[0].hidden_points_counted);
  Window window;
  counted.Get(20, &window);
  for (float m : window.target_mask) ASSERT_EQ(m, 1.0f);  // every step of window 20 is inside the episode
  options.hidden_points = HiddenPoints::kMask;
  const WindowDataset masked = WindowDataset::Load({PickSource()}, options, nullptr);
  EXPECT_FALSE(masked.episodes()[0].hidden_points_counted);
  masked.Get(20, &window);
  EXPECT_LT(std::count(window.target_mask.begin(), window.target_mask.end(), 1.0f),
            static_cast<long>(window.target_mask.size()));  // some points are hidden on the pick sample
}

TEST(WindowDataset, TargetsAreDisplacementsOfTheTracks) {
  WindowOptions options;
  options.num_points = 256;
  options.hidden_points = HiddenPoints::kMask;  // the visibility rule (simulation ground truth counts all by default)
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options, nullptr);
  const Tracks tracks = ReadTracks(PickSource().tracks);
  ASSERT_EQ(dataset.size(), tracks.num_frames);
  EXPECT_EQ(dataset.num_cameras(), 3);
  EXPECT_GT(dataset.action_dim(), 0);
  EXPECT_EQ(dataset.proprio_dim(), dataset.action_dim());
  const EpisodeWindows& episode = dataset.episodes()[0];
  Window window;
  dataset.Get(20, &window);
  EXPECT_EQ(window.frame_index, 20);
  const int H = options.horizon, N = options.num_points;
  for (int k = 0; k < H; ++k) {
    for (int n = 0; n < N; ++n) {
      const int id = episode.track_ids[n];
      const bool counts = tracks.is_visible(20 + k, id) && tracks.is_visible(21 + k, id);
      ASSERT_EQ(window.target_mask[k * N + n], counts ? 1.0f : 0.0f);
      for (int d = 0; d < 3; ++d) {
        const float expected = counts ? tracks.point(21 + k, id)[d] - tracks.point(20 + k, id)[d] : 0.0f;
        ASSERT_EQ(window.targets[(k * N + n) * 3 + d], expected);
      }
    }
  }
  for (int n = 0; n < N; ++n) {
    for (int d = 0; d < 3; ++d) ASSERT_EQ(window.points[n * 3 + d], tracks.point(20, episode.track_ids[n])[d]);
  }
}

TEST(WindowDataset, StaticBodyPointsHaveZeroTargets) {
  WindowOptions options;
  options.num_points = 512;
  options.hidden_points = HiddenPoints::kCount;
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options, nullptr);
  const EpisodeWindows& episode = dataset.episodes()[0];
  Window window;
  double background_abs = 0, robot_abs = 0;
  int background_counted = 0;
  for (int i = 0; i < dataset.size(); ++i) {
    dataset.Get(i, &window);
    for (int k = 0; k < options.horizon; ++k) {
      for (int n = 0; n < options.num_points; ++n) {
        const float mask = window.target_mask[k * options.num_points + n];
        double sum = 0;
        for (int d = 0; d < 3; ++d) sum += std::abs(window.targets[(k * options.num_points + n) * 3 + d]);
        if (episode.labels[n] == static_cast<uint8_t>(PointLabel::kBackground)) {
          background_abs += sum;
          background_counted += mask > 0;
        } else if (episode.labels[n] == static_cast<uint8_t>(PointLabel::kRobot)) {
          robot_abs += sum;
        }
      }
    }
  }
  EXPECT_EQ(background_abs, 0.0);
  EXPECT_GT(background_counted, 1000);
  EXPECT_GT(robot_abs, 1.0);  // metres summed over windows: the arm moves
}

TEST(WindowDataset, PadsAndMasksPastTheEnd) {
  WindowOptions options;
  options.num_points = 64;
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options, nullptr);
  const int T = dataset.episodes()[0].num_frames, A = dataset.action_dim(), H = options.horizon;
  Window window;
  dataset.Get(T - 3, &window);  // steps T-3, T-2 have targets; actions T-3, T-2, T-1 are real
  for (int k = 0; k < H; ++k) {
    EXPECT_EQ(window.action_mask[k], k < 3 ? 1.0f : 0.0f);
    float targets = 0;
    for (int n = 0; n < options.num_points; ++n) targets += window.target_mask[k * options.num_points + n];
    if (k >= 2) {
      EXPECT_EQ(targets, 0.0f) << "step " << k;
    }
    if (k >= 3) {
      for (int a = 0; a < A; ++a) EXPECT_EQ(window.actions[k * A + a], window.actions[2 * A + a]);
    }
  }
}

TEST(WindowDataset, GoalTargetIsTheTerminalDisplacement) {
  WindowOptions options;
  options.num_points = 64;
  options.target = DisplacementTarget::kGoal;
  options.hidden_points = HiddenPoints::kCount;
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options, nullptr);
  const Tracks tracks = ReadTracks(PickSource().tracks);
  const EpisodeWindows& episode = dataset.episodes()[0];
  Window window;
  dataset.Get(10, &window);
  const int H = options.horizon, N = options.num_points;
  for (int n = 0; n < N; ++n) {
    for (int k = 0; k + 1 < H; ++k) EXPECT_EQ(window.target_mask[k * N + n], 0.0f);
    EXPECT_EQ(window.target_mask[(H - 1) * N + n], 1.0f);
    const int id = episode.track_ids[n];
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(window.targets[((H - 1) * N + n) * 3 + d], tracks.point(10 + H, id)[d] - tracks.point(10, id)[d]);
    }
  }
}

TEST(WindowDataset, RobotOnlyAndTwoDimensionalTracks) {
  WindowOptions options;
  options.num_points = 100;
  options.point_set = PointSet::kRobot;
  options.track_2d_camera = "front";
  const WindowDataset dataset = WindowDataset::Load({PickSource()}, options, nullptr);
  const EpisodeWindows& episode = dataset.episodes()[0];
  for (uint8_t label : episode.labels) EXPECT_EQ(label, static_cast<uint8_t>(PointLabel::kRobot));
  int inside = 0;
  for (size_t i = 0; i < episode.usable.size(); ++i) {
    if (!episode.usable[i]) continue;
    ++inside;
    EXPECT_GE(episode.points[2 * i], -0.01f);
    EXPECT_LE(episode.points[2 * i], 1.01f);
  }
  EXPECT_GT(inside, 100);
}

TEST(WindowDataset, RejectsBadInput) {
  const fs::path dir = LinkedSynthetic(testing::TempDir() / "episode");
  WindowOptions options;
  options.num_points = 16;
  const WindowSource source{dir.string(), ""};
  EXPECT_EQ(WindowDataset::Load({source}, options, nullptr).size(), 12);

  options.horizon = 12;
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "at least horizon + 1 = 13 frames");
  options.horizon = 4;
  options.track_2d_camera = "cam9";
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "a camera named 'cam9'");
  options.track_2d_camera.clear();

  Tracks tracks = ReadTracks((dir / "tracks.h5").string());
  Tracks shorter = tracks;
  shorter.num_frames = 11;
  shorter.points.resize(11 * tracks.num_points * 3);
  shorter.visible.resize(11 * tracks.num_points);
  shorter.frame_numbers.clear();
  shorter.timestamps_s.clear();
  shorter.visible_per_camera.clear();
  shorter.camera_names.clear();
  WriteTracks(shorter, (dir / "tracks.h5").string());
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "12 frames (as episode");
  WriteTracks(tracks, (dir / "tracks.h5").string());

  testing::WriteText(dir / "actions.csv", "0, 1\n1, 2\n");
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "none for frame 2");
  testing::WriteText(dir / "actions.csv", "0, 1\n1, 2, 3\n");
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "line 2: expected 1 values");
  fs::remove(dir / "actions.csv");
  EXPECT_INPUT_ERROR(WindowDataset::Load({source}, options, nullptr), "actions.csv: file");
}

}  // namespace
}  // namespace p4d
