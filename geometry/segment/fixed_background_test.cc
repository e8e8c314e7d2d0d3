#include "geometry/segment/fixed_background.h"

#include <cmath>

#include <gtest/gtest.h>

namespace p4d::segment {
namespace {

TEST(DepthQuantile, TakesTheQuantileOfEachPixelsValidDepths) {
  // Four frames of three pixels: depths 1000, 1100, 1200 (and a hole); never any depth; one depth.
  const std::vector<std::vector<uint16_t>> samples = {{1000, 0, 0}, {0, 0, 900}, {1200, 0, 0}, {1100, 0, 0}};
  const double depth_scale_m = 0.001;
  const std::vector<double> high = DepthQuantile(samples, 0.9, depth_scale_m);  // rank round(0.9 x 2) = 2
  ASSERT_EQ(high.size(), 3u);
  EXPECT_DOUBLE_EQ(high[0], 1.2);
  EXPECT_EQ(high[1], 0);
  EXPECT_DOUBLE_EQ(high[2], 0.9);
  EXPECT_DOUBLE_EQ(DepthQuantile(samples, 0.5, depth_scale_m)[0], 1.1);
  EXPECT_DOUBLE_EQ(DepthQuantile(samples, 0.2, depth_scale_m)[0], 1.0);  // rank round(0.4) = 0
}

TEST(FixedForegroundLimit, IsTheBackgroundLessTheMarginsOrInfinityWithoutBackground) {
  SegmentOptions options;
  options.margin_m = 0.02;
  options.margin_rel = 0.01;
  EXPECT_DOUBLE_EQ(FixedForegroundLimit(2.0, options), 2.0 - 0.02 - 0.02);
  EXPECT_TRUE(std::isinf(FixedForegroundLimit(0, options)));
}

}  // namespace
}  // namespace p4d::segment
