#include "tracks/tracker/follow.h"

#include <algorithm>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/random.h"

namespace p4d::tracker {
namespace {

constexpr int kWidth = 160, kHeight = 120;

// Seeded random texture blurred to a few pixels' grain, with a uniform band (no texture) on the right.
cv::Mat Textured(uint64_t seed) {
  cv::Mat noise(kHeight + 40, kWidth + 40, CV_8U);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat blurred;
  cv::GaussianBlur(noise, blurred, cv::Size(0, 0), 1.5);
  cv::Mat image = blurred(cv::Rect(20, 20, kWidth, kHeight)).clone();
  image(cv::Rect(kWidth - 40, 0, 40, kHeight)).setTo(128);
  return image;
}

// The image moved by (dx, dy) pixels, the uniform band staying where it is.
cv::Mat Shifted(const cv::Mat& image, double dx, double dy) {
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat moved;
  cv::warpAffine(image, moved, shift, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  moved(cv::Rect(kWidth - 40, 0, 40, kHeight)).setTo(128);
  return moved;
}

TEST(Follow, FollowPixelsFindWhereTexturedPixelsMoved) {
  const cv::Mat first = Textured(3), second = Shifted(first, 2.5, -1.5);
  const FollowFlow flow = ComputeFollowFlow(first, second);
  std::vector<cv::Point2f> to;
  const std::vector<bool> landed = FollowPixels(flow, first, second, {{60, 60}, {40, 80}}, 1e-4, 0.35, 3, &to);
  ASSERT_EQ(landed, (std::vector<bool>{true, true}));
  EXPECT_NEAR(to[0].x, 62.5, 0.3);
  EXPECT_NEAR(to[0].y, 58.5, 0.3);
  EXPECT_NEAR(to[1].x, 42.5, 0.3);
  EXPECT_NEAR(to[1].y, 78.5, 0.3);
}

TEST(Follow, FollowPixelsRefuseTexturelessPixelsAndPixelsOutside) {
  const cv::Mat first = Textured(3), second = Shifted(first, 2.5, -1.5);
  const FollowFlow flow = ComputeFollowFlow(first, second);
  std::vector<cv::Point2f> to;
  // In the uniform band, left of the image, below it; then a textured pixel.
  const std::vector<bool> landed =
      FollowPixels(flow, first, second, {{kWidth - 15, 60}, {-1, 60}, {60, kHeight}, {60, 60}}, 1e-4, 0.35, 3, &to);
  EXPECT_EQ(landed, (std::vector<bool>{false, false, false, true}));
  EXPECT_EQ(to[0], cv::Point2f(-1, -1));
  // The same textured pixel passes a zero texture limit but not an impossible one.
  EXPECT_TRUE(FollowPixels(flow, first, second, {{60, 60}}, 0, 0.35, 3, &to)[0]);
  EXPECT_FALSE(FollowPixels(flow, first, second, {{60, 60}}, 1e9, 0.35, 3, &to)[0]);
}

TEST(Follow, FollowPixelsRefuseFlowThatDoesNotReturn) {
  // The second image is unrelated to the first: the dense flow lands somewhere, LK back does not return.
  const cv::Mat first = Textured(3), second = Textured(4);
  const FollowFlow flow = ComputeFollowFlow(first, second);
  std::vector<cv::Point2f> from;
  for (int y = 20; y < 100; y += 10) {
    for (int x = 20; x < 100; x += 10) from.emplace_back(x, y);
  }
  std::vector<cv::Point2f> to;
  const std::vector<bool> landed = FollowPixels(flow, first, second, from, 1e-4, 0.35, 3, &to);
  EXPECT_LT(std::count(landed.begin(), landed.end(), true), static_cast<long>(from.size() / 10));
}

TEST(Follow, NearestInGroupOrdersByQueryDistanceWithinTheGroup) {
  const std::vector<Vec3> points = {{0, 0, 0}, {0.3, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.05, 0, 0}};
  const std::vector<int> group = {1, 1, 1, 2, -1};
  const std::vector<std::vector<int>> nearest = NearestInGroup(points, group, 10);
  EXPECT_EQ(nearest[0], (std::vector<int>{2, 1}));  // 3 is another group, 4 none
  EXPECT_EQ(nearest[1], (std::vector<int>{2, 0}));
  EXPECT_TRUE(nearest[3].empty());
  EXPECT_TRUE(nearest[4].empty());
  EXPECT_EQ(NearestInGroup(points, group, 1)[0], (std::vector<int>{2}));
}

TEST(Follow, NeighbourMotionMovesAPointWithItsObservedNeighboursDespiteAnOutlier) {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(0.2, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix();
  motion.translation() = Vec3(0.1, -0.05, 0.2);
  Random random{5};
  std::vector<Vec3> query;
  for (int j = 0; j < 20; ++j) query.emplace_back(random.Uniform(), random.Uniform(), 1 + random.Uniform());
  std::vector<Vec3> current;
  for (const Vec3& p : query) current.push_back(motion * p);
  current[3] += Vec3(0.3, 0, 0);  // slipped
  std::vector<bool> observed(query.size(), true);
  observed[7] = false;
  current[7] = Vec3(9, 9, 9);  // unobserved: its position must not count
  std::vector<int> candidates;
  for (int j = 1; j < 20; ++j) candidates.push_back(j);
  const Vec3 point(0.5, 0.5, 1.5);
  Vec3 moved;
  double residual_m = -1;
  ASSERT_TRUE(NeighbourMotion(candidates, query, current, observed, 128, 0.01, 0.005, point, &moved, &residual_m));
  EXPECT_LT((moved - motion * point).norm(), 1e-9);
  EXPECT_LT(residual_m, 1e-9);  // the outlier is not an inlier
  // Only the first `neighbours` observed candidates count; fewer than 3 is no motion.
  std::vector<bool> two(query.size(), false);
  two[1] = two[2] = true;
  EXPECT_FALSE(NeighbourMotion(candidates, query, current, two, 128, 0.01, 0.005, point, &moved, &residual_m));
}

TEST(Follow, NeighbourMotionReportsHowFarTheNeighboursAreFromMovingRigidly) {
  Random random{9};
  std::vector<Vec3> query, current;
  for (int j = 0; j < 40; ++j) {
    query.emplace_back(random.Uniform(), random.Uniform(), 1 + random.Uniform());
    const double noise_m = 0.002;
    current.push_back(query.back() + Vec3(0.05, 0, 0) +
                      noise_m * Vec3(random.Normal(), random.Normal(), random.Normal()));
  }
  std::vector<int> candidates(query.size());
  for (size_t j = 0; j < query.size(); ++j) candidates[j] = static_cast<int>(j);
  Vec3 moved;
  double residual_m = 0;
  ASSERT_TRUE(NeighbourMotion(candidates, query, current, std::vector<bool>(query.size(), true), 128, 0.01, 0.005,
                              Vec3(0.5, 0.5, 1.5), &moved, &residual_m));
  EXPECT_NEAR(residual_m, 0.002 * std::sqrt(3.0), 0.0012);  // 3-D noise of 2 mm per axis, less what the fit absorbs
  EXPECT_NEAR((moved - Vec3(0.55, 0.5, 1.5)).norm(), 0, 0.003);
}

}  // namespace
}  // namespace p4d::tracker
