#include "geometry/depth_noise.h"
#include "geometry/sensor_fit.h"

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

// A disparity sensor's depth takes the values 1 / (c k) (steps c z^2): FitDepthQuantisation finds c back; depth in
// every unit (no quantisation above the file's) gives 0.
TEST(FitDepthQuantisation, FindsTheStepOfQuantisedDepth) {
  const double scale_m = 1.0 / 5000, c = 0.003;
  DepthImage quantised{640, 480, std::vector<uint16_t>(640 * 480)}, fine = quantised;
  for (size_t p = 0; p < quantised.data.size(); ++p) {
    const double z = 0.6 + 3.4 * static_cast<double>(p) / quantised.data.size();  // a ramp from 0.6 to 4 m
    const double level = std::round(1 / (c * z));
    quantised.data[p] = static_cast<uint16_t>(std::lround(1 / (c * level) / scale_m));
    fine.data[p] = static_cast<uint16_t>(std::lround(z / scale_m));
  }
  std::vector<QuantisationBin> table;
  EXPECT_NEAR(FitDepthQuantisation({&quantised}, scale_m, 0.5, &table), c, 0.1 * c);
  EXPECT_GE(table.size(), 3u);
  EXPECT_EQ(FitDepthQuantisation({&fine}, scale_m, 0.5, nullptr), 0);
}

}  // namespace
}  // namespace p4d
