#include "export/ply.h"

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

TEST(PointCloudPly, BinaryRoundTripWithLabels) {
  const auto path = (testing::TempDir() / "c.ply").string();
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) {
    cloud.points_in_world.emplace_back(0.01f * i, -0.5f + i, 3.25f);
    cloud.colors.push_back({static_cast<uint8_t>(i), 2, 250});
    cloud.labels.push_back(static_cast<uint16_t>(i * 600));
  }
  WritePointCloudPly(cloud, path);
  const std::string bytes = ReadFileToString(path);
  EXPECT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(bytes.find("element vertex 100\n"), std::string::npos);
  EXPECT_NE(bytes.find("property ushort label\n"), std::string::npos);
  const size_t header = bytes.find("end_header\n") + 11;
  EXPECT_EQ(bytes.size() - header, 100u * (12 + 3 + 2));
  const PointCloud back = ReadPointCloudPly(path);
  EXPECT_EQ(back.points_in_world, cloud.points_in_world);
  EXPECT_EQ(back.colors, cloud.colors);
  EXPECT_EQ(back.labels, cloud.labels);
}

TEST(PointCloudPly, ReadsAsciiAndRejectsTruncatedBinary) {
  const auto dir = testing::TempDir();
  testing::WriteText(dir / "a.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                                    "property double z\nend_header\n1 2 3\n4 5 6\n");
  const PointCloud cloud = ReadPointCloudPly((dir / "a.ply").string());
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.points_in_world[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_FALSE(cloud.has_labels());
  testing::WriteText(dir / "b.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n12345678");
  EXPECT_INPUT_ERROR(ReadPointCloudPly((dir / "b.ply").string()), "vertex data: expected 2 vertices, found a truncated file");
}

TEST(TracksPly, OnePolylinePerTrackColouredByTime) {
  const auto path = (testing::TempDir() / "t.ply").string();
  Tracks tracks = Tracks::Zeros(4, 3);
  for (int t = 0; t < 4; ++t) {
    for (int n = 0; n < 3; ++n) {
      tracks.point(t, n) = Eigen::Vector3f(n, 0.1f * t, 0);
      tracks.visible[t * 3 + n] = !(n == 1 && t == 2);
    }
  }
  TracksPlySummary all = WriteTracksPly(tracks, path, TracksPlyOptions());
  EXPECT_EQ(all.vertices, 12);
  EXPECT_EQ(all.edges, 9);
  const std::string bytes = ReadFileToString(path);
  EXPECT_NE(bytes.find("element edge 9\nproperty int vertex1\nproperty int vertex2\n"), std::string::npos);
  const PointCloud vertices = ReadPointCloudPly(path);
  ASSERT_EQ(vertices.size(), 12u);
  EXPECT_EQ(vertices.points_in_world[3], Eigen::Vector3f(0, 0.3f, 0));  // track 0 frame 3
  EXPECT_NE(vertices.colors[0], vertices.colors[3]);                    // first and last frame differ in colour
  // Hidden frames dropped: track 1 loses frame 2 and both edges touching it.
  TracksPlyOptions visible_only;
  visible_only.visible_only = true;
  const TracksPlySummary visible = WriteTracksPly(tracks, path, visible_only);
  EXPECT_EQ(visible.vertices, 11);
  EXPECT_EQ(visible.edges, 7);
  TracksPlyOptions stride;
  stride.frame_stride = 2;
  EXPECT_EQ(WriteTracksPly(tracks, path, stride).edges, 3);
}

}  // namespace
}  // namespace p4d
