#include "geometry/frame_name.h"

#include <gtest/gtest.h>

namespace p4d {
namespace {

TEST(FrameFileName, PadsTheFrameNumberToSixDigitsAtLeast) {
  EXPECT_EQ(FrameFileName(0), "000000.png");
  EXPECT_EQ(FrameFileName(42, ".jpg"), "000042.jpg");
  EXPECT_EQ(FrameFileName(1234567), "1234567.png");
  EXPECT_EQ(FrameFileName(7, ""), "000007");
  EXPECT_EQ(FrameFileName(999999999999999999LL), "999999999999999999.png");  // the 18 digits a name may have
}

}  // namespace
}  // namespace p4d
