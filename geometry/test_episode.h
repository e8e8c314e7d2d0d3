// Helpers for the unit tests (not part of any library): a small synthetic episode (64 x 48, colour, depth and
// masks of the analytic scene) written under the test's temporary folder.
#pragma once

#include <filesystem>

#include "core/test_util.h"
#include "geometry/synthetic/synthetic_scene.h"

namespace p4d::testing {

inline std::filesystem::path MakeSyntheticEpisode(int frames = 3) {
  const std::filesystem::path dir = TempDir() / "episode";
  SyntheticSceneOptions options;
  options.width = 64;
  options.height = 48;
  options.num_frames = frames;
  options.num_track_points = 0;
  WriteSyntheticEpisode(SyntheticScene(options), dir.string(), nullptr);
  return dir;
}

}  // namespace p4d::testing
