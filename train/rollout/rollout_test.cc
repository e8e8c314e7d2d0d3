#include "train/rollout/rollout.h"

#include <gtest/gtest.h>

namespace p4d {
namespace {

TEST(Rollout, WilsonIntervalMatchesTheFormula) {
  double low = 0, high = 0;
  WilsonInterval(5, 10, &low, &high);  // p = 0.5, n = 10: 0.5 -+ 0.2634
  EXPECT_NEAR(low, 0.2366, 1e-4);
  EXPECT_NEAR(high, 0.7634, 1e-4);
  WilsonInterval(0, 10, &low, &high);  // never 0 wide at the ends
  EXPECT_EQ(low, 0.0);
  EXPECT_NEAR(high, 0.2775, 1e-4);
  WilsonInterval(10, 10, &low, &high);
  EXPECT_NEAR(low, 0.7225, 1e-4);
  EXPECT_EQ(high, 1.0);
  WilsonInterval(16, 20, &low, &high);
  EXPECT_NEAR(low, 0.5840, 1e-4);
  EXPECT_NEAR(high, 0.9193, 1e-4);
}

}  // namespace
}  // namespace p4d
