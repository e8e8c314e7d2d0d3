#include "tracks/tracks.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d {
namespace {

TEST(Tracks, ZerosHasConsistentShapes) {
  const Tracks tracks = Tracks::Zeros(4, 3);
  EXPECT_EQ(tracks.points.size(), 36u);
  EXPECT_EQ(tracks.visible.size(), 12u);
  EXPECT_NO_THROW(tracks.Check("t.h5"));
}

TEST(Tracks, PointAccessorAddressesFrameAndTrack) {
  Tracks tracks = Tracks::Zeros(2, 3);
  tracks.point(1, 2) = Eigen::Vector3f(1, 2, 3);
  EXPECT_EQ(tracks.points[3 * (1 * 3 + 2) + 1], 2.0f);
}

TEST(Tracks, CheckRejectsNanNamingFrameAndPoint) {
  Tracks tracks = Tracks::Zeros(3, 5);
  tracks.point(2, 4).y() = std::nanf("");
  EXPECT_INPUT_ERROR(tracks.Check("t.h5"), "t.h5: points: expected finite coordinates, found NaN at frame 2, point 4");
}

TEST(Tracks, CheckRejectsWrongShapesAndCodes) {
  Tracks tracks = Tracks::Zeros(3, 5);
  tracks.visible.pop_back();
  EXPECT_INPUT_ERROR(tracks.Check("t.h5"), "visible: expected 15 values");
  tracks = Tracks::Zeros(3, 5);
  tracks.query_frame[1] = 3;
  EXPECT_INPUT_ERROR(tracks.Check("t.h5"), "query_frame: expected frame indices in [0, 3), found 3 for point 1");
  tracks = Tracks::Zeros(3, 5);
  tracks.label[0] = 9;
  EXPECT_INPUT_ERROR(tracks.Check("t.h5"), "label: expected codes 0..3");
  tracks = Tracks::Zeros(3, 5);
  tracks.camera_names = {"a"};
  EXPECT_INPUT_ERROR(tracks.Check("t.h5"), "visible_per_camera: expected 15 values");
}

}  // namespace
}  // namespace p4d
