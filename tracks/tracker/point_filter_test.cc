#include "tracks/tracker/point_filter.h"

#include <random>

#include <gtest/gtest.h>

namespace p4d::tracker {
namespace {

// Observations of a point seen along +z: sigma_along along the ray, sigma_across across it.
PointObservation Noisy(const Vec3& truth, double along_m, double across_m, std::mt19937_64* random) {
  std::normal_distribution<double> unit;
  const Vec3 noise(across_m * unit(*random), across_m * unit(*random), along_m * unit(*random));
  return {truth + noise, Vec3::UnitZ(), along_m, across_m};
}

TEST(PointFilter, AStillPointsDepthNoiseIsAveragedAway) {
  std::mt19937_64 random(1);
  const Vec3 truth(0.1, 0.2, 4.0);
  PointFilter filter(truth);
  double last_error = 0, raw_error = 0;
  for (int t = 0; t < 100; ++t) {
    filter.Predict({});
    const PointObservation o = Noisy(truth, 0.04, 0.002, &random);  // a Kinect at 4 m: 4 cm along the ray
    filter.Update(o);
    if (t >= 50) {
      last_error += (filter.position() - truth).norm() / 50;
      raw_error += (o.world - truth).norm() / 50;
    }
  }
  EXPECT_LT(last_error, raw_error / 2);  // measured: 14 mm against 34 mm raw
}

TEST(PointFilter, AMovingPointIsFollowedWithoutLag) {
  std::mt19937_64 random(2);
  const Vec3 start(0, 0, 1), velocity(0.005, -0.002, 0.001);  // metres per frame
  PointFilter filter(start);
  double error = 0;
  for (int t = 1; t <= 60; ++t) {
    filter.Predict({});
    EXPECT_TRUE(filter.Update(Noisy(start + t * velocity, 0.003, 0.001, &random)) || t < 3);
    if (t > 30) error += (filter.position() - (start + t * velocity)).norm() / 30;
  }
  EXPECT_LT(error, 0.0025);  // measured 2.0 mm (observations 3 mm along, 1 mm across)
  EXPECT_NEAR(filter.velocity().x(), velocity.x(), 0.002);
}

TEST(PointFilter, ASuddenMotionRestartsFromTheObservation) {
  std::mt19937_64 random(3);
  const Vec3 start(0, 0, 1);
  PointFilter filter(start);
  for (int t = 0; t < 20; ++t) {
    filter.Predict({});
    filter.Update(Noisy(start, 0.002, 0.001, &random));
  }
  filter.Predict({});
  const Vec3 moved = start + Vec3(0.1, 0, 0);  // picked up: 10 cm in one frame
  EXPECT_FALSE(filter.Update({moved, Vec3::UnitZ(), 0.002, 0.001}));
  EXPECT_NEAR((filter.position() - moved).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace p4d::tracker
