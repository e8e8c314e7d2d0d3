#include "geometry/depth_noise.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace p4d {
namespace {

// Changes of still pixels between two frames drawn from a known noise model: sigma(z)^2 = floor^2 + (k z^2)^2 per
// frame, the difference of two frames, depths spread over [near_m, far_m].
std::vector<StillChange> SimulatedChanges(double floor_m, double at_1m_m, uint64_t seed, double near_m = 0.5,
                                          double far_m = 4.0) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> depth(near_m, far_m);
  std::normal_distribution<double> unit;
  std::vector<StillChange> changes;
  for (int i = 0; i < 40000; ++i) {
    const double z = depth(random), sigma = std::hypot(floor_m, at_1m_m * z * z);
    changes.push_back({static_cast<float>(z), static_cast<float>(std::abs(sigma * (unit(random) - unit(random))))});
  }
  return changes;
}

TEST(DepthNoise, TheModelIsRecoveredFromStillPixels) {
  const DepthNoise sensor = FitDepthNoise(SimulatedChanges(0, 0.002, 1));  // a fixed structured-light camera
  EXPECT_NEAR(sensor.at_1m_m, 0.002, 0.0001);
  EXPECT_LT(sensor.floor_m, 0.0003);
  const DepthNoise moving = FitDepthNoise(SimulatedChanges(0.002, 0.0025, 2));  // plus a pose error floor
  EXPECT_NEAR(moving.at_1m_m, 0.0025, 0.00015);
  EXPECT_NEAR(moving.floor_m, 0.002, 0.0003);
  EXPECT_EQ(FitDepthNoise(SimulatedChanges(0, 0, 3)).Sigma(1.0), 0);  // exact renders
  // One depth only: the floor cannot be told from the z^2 term, which takes it all.
  const DepthNoise flat = FitDepthNoise(SimulatedChanges(0.001, 0.002, 4, 1.0, 1.1));
  EXPECT_EQ(flat.floor_m, 0);
  EXPECT_NEAR(flat.at_1m_m, std::hypot(0.001, 0.002), 0.0002);
}

}  // namespace
}  // namespace p4d
