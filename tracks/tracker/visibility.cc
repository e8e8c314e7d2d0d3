#include "tracks/tracker/visibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "geometry/sensor_fit.h"

namespace p4d::tracker {
namespace {

constexpr size_t kNoisePixelStride = 3;      // every third pixel is enough for the noise estimate
constexpr size_t kMinNoiseSamples = 100;     // fewer still pixels give no estimate
constexpr int kNoiseSpreadFrames = 4;        // frames spread over the episode compared with the query frame
// A tangent plane seen this obliquely (cosine to the ray) is not trusted for the expected depth.
constexpr double kMinRayCosine = 0.05;
// The depth quantisation is fitted per depth bin of this size, metres (as `p4d sensor` does).
constexpr double kQuantisationBin_m = 0.5;
// A reading that sticks to a quantisation level is off the surface by up to half a step: uniform, sigma = step /
// sqrt(12).
const double kQuantisationSigmaPerStep = 1 / std::sqrt(12.0);



}  // namespace


DepthNoise EstimateDepthNoise(const Episode& episode, const std::vector<View>& views,
                              const std::vector<RayTable>& rays, int query_frame, bool quantisation_floor) {
  const int num_frames = episode.num_frames();
  if (num_frames < 2) return {};
  // The next frame (the sensor's own noise), and frames spread over the episode (with a moving camera, the poses'
  // error over longer baselines).
  std::set<int> others{query_frame + 1 < num_frames ? query_frame + 1 : query_frame - 1};
  for (int k = 1; k <= kNoiseSpreadFrames; ++k) {
    others.insert(static_cast<int>(std::lround(static_cast<double>(k) * (num_frames - 1) / kNoiseSpreadFrames)));
  }
  others.erase(query_frame);
  std::vector<StillChange> changes;
  double quantisation_at_1m_m = 0;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    std::vector<View> seconds;
    for (int other : others) {
      seconds.push_back(LoadView(episode, c, other));
      const View& first = views[c];
      const View& second = seconds.back();
      AppendStillChanges({&first.depth, first.mask.data.empty() ? nullptr : &first.mask, first.world_from_camera},
                         {&second.depth, second.mask.data.empty() ? nullptr : &second.mask, second.world_from_camera},
                         camera, rays[c], kNoisePixelStride, &changes);
    }
    if (!quantisation_floor) continue;
    std::vector<const DepthImage*> depths{&views[c].depth};
    for (const View& second : seconds) depths.push_back(&second.depth);
    quantisation_at_1m_m =
        std::max(quantisation_at_1m_m, FitDepthQuantisation(depths, camera.depth_scale_m, kQuantisationBin_m, nullptr));
  }
  DepthNoise noise = changes.size() < kMinNoiseSamples ? DepthNoise{} : FitDepthNoise(std::move(changes));
  // A sensor that quantises its depth is never more precise than its steps: readings that stick to a level change
  // by 0 between frames (most pixels of a Kinect's), and where the scene moves before a fixed camera the estimate
  // collapses towards 0. (Not by default: clean renders quantise far depth too, 2.4 mm x z^2 beyond 1.5 m, and
  // their exact visibility wants the estimate's 0 — the pick sample loses 1.4 3D-AJ with the floor.)
  noise.at_1m_m = std::max(noise.at_1m_m, kQuantisationSigmaPerStep * quantisation_at_1m_m);
  return noise;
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
  const bool clean = IsClean(margin.noise);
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
