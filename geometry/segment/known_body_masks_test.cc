#include "geometry/segment/known_body_masks.h"

#include <gtest/gtest.h>

#include "geometry/segment/test_scene.h"

namespace p4d::segment {
namespace {

// Body 1 ("hand"): a 5 cm square patch of the wall at 1 m around the optical axis, points 2 mm apart.
class PatchBody : public KnownBodies {
 public:
  std::vector<std::string> BodyNames() const override { return {"base", "hand"}; }
  void SurfaceAt(int frame_index, std::vector<Eigen::Vector3f>* points_in_world, std::vector<int>* body) override {
    requested_frame = frame_index;
    for (int i = -12; i <= 12; ++i) {
      for (int j = -12; j <= 12; ++j) {
        points_in_world->push_back(Eigen::Vector3f(0.002f * i, 0.002f * j, 1.0f));
        body->push_back(1);
      }
    }
  }
  int requested_frame = -1;
};

TEST(LabelKnownBodies, PixelsOnABodysSurfaceTakeItsValueTheRestKeepTheirs) {
  const Episode episode = fixture::OneCameraEpisode(3);
  const std::vector<RayTable> rays = {RayTable::Compute(episode.rig.cameras[0].intrinsics)};
  const SegmentOptions options;
  const SegmentInputs inputs{episode, options, rays};
  const CameraIntrinsics& k = episode.rig.cameras[0].intrinsics;
  SegmentFrame frame;
  frame.f = 2;
  frame.depths = {fixture::WallDepth(k, 1000)};
  frame.masks.resize(1);
  frame.masks[0].width = k.width;
  frame.masks[0].height = k.height;
  frame.masks[0].data.assign(static_cast<size_t>(k.width) * k.height, 7);
  PatchBody body;
  LabelKnownBodies(inputs, &body, &frame);
  EXPECT_EQ(body.requested_frame, 2);
  const auto at = [&](int u, int v) { return frame.masks[0].data[static_cast<size_t>(v) * k.width + u]; };
  EXPECT_EQ(at(16, 12), 2);  // 1 + body 1: 12.5 mm off the axis, on the patch
  EXPECT_EQ(at(0, 0), 7);    // 0.39 m off the axis
  frame.depths[0] = fixture::WallDepth(k, 1050);  // 5 cm behind the patch: not on it
  frame.masks[0].data.assign(frame.masks[0].data.size(), 0);
  LabelKnownBodies(inputs, &body, &frame);
  EXPECT_EQ(at(16, 12), 0);
}

}  // namespace
}  // namespace p4d::segment
