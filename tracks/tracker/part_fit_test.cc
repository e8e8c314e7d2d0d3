#include "tracks/tracker/part_fit.h"

#include <gtest/gtest.h>

#include "core/random.h"
#include "tracks/tracker/test_views.h"

namespace p4d::tracker {
namespace {

// A known rigid motion: 5 degrees about a tilted axis and a few centimetres.
Eigen::Isometry3d KnownMotion() {
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(5 * M_PI / 180, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  motion.translation() = Vec3(0.02, -0.015, 0.03);
  return motion;
}

// An asymmetric cloud of points around (0, 0, 1), seeded.
std::vector<Vec3> Cloud(int count, uint64_t seed) {
  Random random{seed};
  std::vector<Vec3> points;
  for (int i = 0; i < count; ++i) {
    points.emplace_back(0.1 * random.Uniform(), 0.05 * random.Uniform() - 0.02, 1 + 0.03 * random.Uniform());
  }
  return points;
}

double PoseError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

TEST(PartFit, FitRigidRecoversAKnownMotion) {
  const std::vector<Vec3> from = Cloud(50, 1);
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.push_back(KnownMotion() * p);
  EXPECT_LT(PoseError(FitRigid(from, to), KnownMotion()), 1e-9);
}

TEST(PartFit, TheRobustFitIgnoresOutliers) {
  const std::vector<Vec3> from = Cloud(100, 2);
  std::vector<Vec3> to;
  for (size_t k = 0; k < from.size(); ++k) {
    to.push_back(KnownMotion() * from[k] + (k % 5 == 0 ? Vec3(0.05, 0.08, -0.04) : Vec3::Zero()));  // 20 % off
  }
  const RobustFit fit = FitRigidRobust(from, to, Eigen::Isometry3d::Identity(), 0.005, 0.005);
  EXPECT_TRUE(fit.rotation);
  EXPECT_EQ(fit.inliers, 80);
  EXPECT_LT(PoseError(fit.pose, KnownMotion()), 1e-6);
}

TEST(PartFit, CollinearPointsUpdateTheTranslationOnly) {
  std::vector<Vec3> from, to;
  for (int k = 0; k < 10; ++k) {
    from.emplace_back(0.01 * k, 0, 1);
    to.push_back(from.back() + Vec3(0.01, 0.02, 0));
  }
  const RobustFit fit = FitRigidRobust(from, to, Eigen::Isometry3d::Identity(), 0.005, 0.005);
  EXPECT_FALSE(fit.rotation);
  EXPECT_LT((fit.pose.translation() - Vec3(0.01, 0.02, 0)).norm(), 1e-12);
  EXPECT_LT((fit.pose.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(PartFit, GaussNewtonOnFlowAloneConvergesToTheMotion) {
  const std::vector<Vec3> from = Cloud(40, 3);
  std::vector<Vec3> to;
  for (const Vec3& p : from) to.push_back(KnownMotion() * p);
  const Refinement refined = RefinePartPose(Eigen::Isometry3d::Identity(), from, to, PartModel{}, 1, {}, 0.005, 0.02, 8);
  EXPECT_EQ(refined.surface_matches, 0);
  EXPECT_LT(PoseError(refined.pose, KnownMotion()), 1e-6);
}

TEST(PartFit, IcpReFindsAMovedModel) {
  const std::vector<Vec3> model = Cloud(200, 4);
  std::vector<Vec3> data;
  for (const Vec3& p : model) data.push_back(KnownMotion() * p);
  // From far away (4 cm, 5 degrees) after moving the model onto the data's centroid ...
  EXPECT_LT(PoseError(RelocalisePart(Eigen::Isometry3d::Identity(), data, model, 20, true), KnownMotion()), 1e-6);
  // ... and from near the answer without.
  Eigen::Isometry3d near = KnownMotion();
  near.pretranslate(Vec3(0.002, 0, -0.001));
  EXPECT_LT(PoseError(RelocalisePart(near, data, model, 20, false), KnownMotion()), 1e-6);
}

// A hollow of three slanted walls (normals far enough apart to hold all six degrees of freedom) seen by one camera:
// its model from the query frame, registered to the depth of the moved hollow, recovers the motion to the depth's
// quantisation and sampling.
TEST(PartFit, RegistrationToMaskedDepthRecoversAMovedHollow) {
  const CameraIntrinsics k = testing::TestIntrinsics();
  const RayTable rays = RayTable::Compute(k);
  // Walls through (0, 0, 1) with normals pointing away from the camera, which sees them from inside.
  const std::vector<Vec3> normals = {{0.6, 0, 1}, {-0.6, 0.4, 1}, {0, -0.7, 1}};
  auto hollow = [&](const Eigen::Isometry3d& pose) {
    return [&normals, pose](double x, double y) {
      double nearest = 0;
      for (const Vec3& normal : normals) {
        const Vec3 m = pose.linear() * normal, c = pose * Vec3(0, 0, 1);
        const double s = m.dot(c) / m.dot(Vec3(x, y, 1));  // the ray's parameter is the depth (unit-z ray)
        if (s > 0 && (nearest == 0 || s < nearest)) nearest = s;
      }
      return nearest;
    };
  };
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix();
  motion.translation() = Vec3(0.004, -0.003, 0.006);
  const View before = testing::MakeView(k, hollow(Eigen::Isometry3d::Identity()), 1);
  const View after = testing::MakeView(k, hollow(motion), 1);
  Random random{5};
  const std::map<int, PartModel> models =
      BuildPartModels({{&before, &k, &rays}}, {1}, 0.03, DepthNoise{}, 400, &random);
  ASSERT_EQ(models.count(1), 1u);
  ASSERT_GE(models.at(1).point.size(), 250u);  // measured 300
  const Refinement refined =
      RefinePartPose(Eigen::Isometry3d::Identity(), {}, {}, models.at(1), 1, {{&after, &k, &rays}}, 0.005, 0.02, 30);
  EXPECT_GT(refined.surface_matches, 250);
  EXPECT_LT((refined.pose.translation() - motion.translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(refined.pose.linear() * motion.linear().transpose()).angle(), 0.2 * M_PI / 180);
  const Agreement agreement = SurfaceAgreement(refined.pose, models.at(1), 1, {{&after, &k, &rays}}, 0.01, 0.02);
  EXPECT_GT(agreement.ratio(), 0.95);
}

}  // namespace
}  // namespace p4d::tracker
