#include "tracks/tracker/visibility.h"

#include <algorithm>
#include <cmath>

namespace p4d::tracker {
namespace {

constexpr size_t kNoisePixelStride = 3;      // every third pixel is enough for the noise estimate
constexpr double kMaxStillChangeRel = 0.05;  // larger depth changes are motion, not noise
constexpr size_t kMinNoiseSamples = 100;     // fewer still pixels give no estimate
constexpr double kMadToSigma = 1.4826;       // median absolute deviation -> standard deviation (Gaussian)
// A tangent plane seen this obliquely (cosine to the ray) is not trusted for the expected depth.
constexpr double kMinRayCosine = 0.05;

}  // namespace

double EstimateDepthNoise(const Episode& episode, const std::vector<View>& views, int query_frame) {
  const int num_frames = episode.num_frames();
  for (const RigCamera& camera : episode.rig.cameras) {
    if (camera.is_moving()) return 0;
  }
  if (num_frames < 2) return 0;
  const int other = query_frame + 1 < num_frames ? query_frame + 1 : query_frame - 1;
  std::vector<float> ratios;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const View second = LoadView(episode, c, other);
    const View& first = views[c];
    for (size_t k = 0; k < first.depth.data.size(); k += kNoisePixelStride) {
      if (!first.mask.data.empty() && (first.mask.data[k] != 0 || second.mask.data[k] != 0)) continue;
      const double a = first.depth.data[k] * first.depth_scale_m, b = second.depth.data[k] * second.depth_scale_m;
      if (a <= 0 || b <= 0 || std::abs(a - b) > kMaxStillChangeRel * a) continue;
      ratios.push_back(static_cast<float>(std::abs(a - b) / (a * a)));
    }
  }
  if (ratios.size() < kMinNoiseSamples) return 0;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  // The difference of two frames has sqrt(2) times one frame's deviation.
  return ratios[ratios.size() / 2] * kMadToSigma / std::sqrt(2.0);
}

bool ProjectedDepth(const View& view, const CameraIntrinsics& intrinsics, const Vec3& world, double edge_jump_rel,
                    Eigen::Vector2d* pixel, double* observed_m, double* predicted_m) {
  const Vec3 p = view.camera_from_world * world;
  if (p.z() <= 0) return false;
  *pixel = intrinsics.Project(p);
  const int u = static_cast<int>(std::lround(pixel->x())), v = static_cast<int>(std::lround(pixel->y()));
  if (!view.inside(u, v)) return false;
  *predicted_m = p.z();
  *observed_m = DepthNear(view, u, v, p.z(), edge_jump_rel, nullptr);
  return *observed_m > 0;
}

int VisibleIn(const RegistrationView& camera, const Vec3& world, const Vec3& normal, int segment,
              const DepthMargin& margin, double edge_jump_rel) {
  const View& view = *camera.view;
  const Vec3 p = view.camera_from_world * world;
  if (p.z() <= 0) return 0;
  const Eigen::Vector2d pixel = camera.intrinsics->Project(p);
  const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
  if (!view.inside(u, v)) return 0;
  const int m = MaskAt(view, pixel.x(), pixel.y());
  const bool own_segment = segment < 0 || m < 0 || m == segment;
  double expected = p.z();
  if (normal.squaredNorm() > 0) {
    const Vec3 n_camera = view.camera_from_world.linear() * normal;
    if (n_camera.dot(p) >= 0) return 0;  // faces away
    const Vec3 ray(camera.rays->x(u, v), camera.rays->y(u, v), 1.0);
    const double along = n_camera.dot(ray);
    if (std::isfinite(ray.x()) && std::abs(along) > kMinRayCosine * ray.norm()) expected = n_camera.dot(p) / along;
  }
  double observed = view.depth_m(u, v);
  if (observed <= 0) {
    observed = DepthNear(view, u, v, expected, edge_jump_rel, nullptr);
    if (observed <= 0) return own_segment ? -1 : 0;
  }
  if (std::abs(observed - expected) > margin.At(expected)) return 0;
  return own_segment ? 1 : 0;
}

Vec3 QueryNormal(const std::vector<RegistrationView>& cameras, const Vec3& query, const DepthMargin& margin,
                 double edge_jump_rel) {
  Vec3 sum = Vec3::Zero();
  const bool clean = margin.noise_at_1m_m < kCleanDepthNoiseAt1m_m;
  for (const RegistrationView& r : cameras) {
    Eigen::Vector2d pixel;
    double observed = 0, predicted = 0;
    if (!ProjectedDepth(*r.view, *r.intrinsics, query, edge_jump_rel, &pixel, &observed, &predicted) ||
        std::abs(observed - predicted) > margin.At(predicted)) {
      continue;
    }
    const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
    Vec3 normal = Vec3::Zero();
    if (clean && !SurfaceNormal(r, u, v, kNormalTolerance_m + kCleanNormalToleranceRel * predicted, &normal)) continue;
    if (!clean && !PlaneNormal(r, u, v, kPlaneHalfWindowPx, kPlaneBand_m,
                               kNormalTolerance_m + kNoiseSigmas * margin.Noise(predicted), -1, &normal)) {
      continue;
    }
    sum += normal;
  }
  return sum.norm() > 0 ? Vec3(sum.normalized()) : Vec3::Zero();
}

}  // namespace p4d::tracker
