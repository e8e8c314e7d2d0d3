#include "geometry/segment/mask_output.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/test_util.h"
#include "geometry/segment/test_scene.h"

namespace p4d::segment {
namespace {
namespace fs = std::filesystem;

TEST(FillDepthHoles, AHoleInASeenSurfaceTakesTheValueAroundItTheEdgeOfEmptySpaceDoesNot) {
  const CameraIntrinsics k = fixture::SmallIntrinsics();
  DepthImage depth = fixture::WallDepth(k, 1000);
  LabelImage mask{k.width, k.height, std::vector<uint16_t>(static_cast<size_t>(k.width) * k.height, 0)};
  const auto index = [&](int u, int v) { return static_cast<size_t>(v) * k.width + u; };
  for (int v = 5; v < 15; ++v) {
    for (int u = 5; u < 15; ++u) mask.data[index(u, v)] = 4;  // a body's pixels
  }
  depth.data[index(10, 10)] = 0;  // a hole inside the body
  for (int v = 0; v < k.height; ++v) {
    for (int u = 15; u < k.width; ++u) depth.data[index(u, v)] = 0;  // no depth right of the body
  }
  FillDepthHoles(depth, &mask);
  EXPECT_EQ(mask.data[index(10, 10)], 4);
  EXPECT_EQ(mask.data[index(15, 10)], 0);  // next to the body, but the edge of empty space
  EXPECT_EQ(mask.data[index(20, 10)], 0);
}

TEST(PrepareOutput, RefusesExistingMasksAndCleansUpAfterAnInterruptedRename) {
  const Episode episode = fixture::OneCameraEpisode();
  const fs::path out = fs::path(::testing::TempDir()) / "mask_output_prepare";
  fs::remove_all(out);
  fs::create_directories(out / "cam0" / "mask");
  EXPECT_INPUT_ERROR(PrepareOutput(episode, out.string()), "cam0/mask: masks: expected no masks there yet");
  p4d::testing::WriteText(out / ".p4d_segment_incomplete", "moving\n");
  p4d::testing::WriteText(out / "masks.yaml", "values: []\n");
  const MaskOutput output = PrepareOutput(episode, out.string());
  EXPECT_FALSE(fs::exists(out / "cam0" / "mask"));
  EXPECT_FALSE(fs::exists(out / "masks.yaml"));
  EXPECT_FALSE(fs::exists(output.incomplete));
  p4d::testing::WriteText(out / "masks.yaml", "values: []\n");
  EXPECT_INPUT_ERROR(PrepareOutput(episode, out.string()), "masks.yaml: masks.yaml: expected no masks.yaml there yet");
}

}  // namespace
}  // namespace p4d::segment
