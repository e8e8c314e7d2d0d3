#include "tracks/tracker/visibility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace p4d::tracker {
namespace {

constexpr size_t kNoisePixelStride = 3;      // every third pixel is enough for the noise estimate
constexpr double kMaxStillChangeRel = 0.05;  // larger depth changes are motion, not noise
constexpr size_t kMinNoiseSamples = 100;     // fewer still pixels give no estimate
constexpr int kNoiseSpreadFrames = 4;        // frames spread over the episode compared with the query frame
// A tangent plane seen this obliquely (cosine to the ray) is not trusted for the expected depth.
constexpr double kMinRayCosine = 0.05;



// Depth (metres) at sub-pixel (x, y), bilinear over the 2 x 2 pixels around it; 0 when one of them has no depth or
// they straddle a depth change above kMaxStillChangeRel (an edge: interpolation would invent a surface).
double BilinearDepth(const View& view, double x, double y) {
  const int u = static_cast<int>(std::floor(x)), v = static_cast<int>(std::floor(y));
  if (u < 0 || v < 0 || u + 1 >= view.depth.width || v + 1 >= view.depth.height) return 0;
  const double z00 = view.depth_m(u, v), z10 = view.depth_m(u + 1, v), z01 = view.depth_m(u, v + 1),
               z11 = view.depth_m(u + 1, v + 1);
  const double low = std::min({z00, z10, z01, z11}), high = std::max({z00, z10, z01, z11});
  if (low <= 0 || high - low > kMaxStillChangeRel * low) return 0;
  const double a = x - u, b = y - v;
  return (1 - b) * ((1 - a) * z00 + a * z10) + b * ((1 - a) * z01 + a * z11);
}

// Appends the depth changes of still pixels between two views of one camera: each pixel of `first` (off the masks) lifted
// with its pose and depth, moved into `second` with its pose, compared there with the depth at the sub-pixel it
// projects to. With a fixed camera this is the pixel-wise change; with a moving one it holds the poses' error too,
// which a visibility margin must absorb as well.
void AppendStillChanges(const View& first, const View& second, const CameraIntrinsics& intrinsics,
                        const RayTable& rays, bool fixed, std::vector<StillChange>* changes) {
  const Eigen::Isometry3d second_from_first = second.camera_from_world * first.world_from_camera;
  const int width = first.depth.width;
  for (size_t k = 0; k < first.depth.data.size(); k += kNoisePixelStride) {
    if (!first.mask.data.empty() && (first.mask.data[k] != 0 || second.mask.data[k] != 0)) continue;
    const double a = first.depth.data[k] * first.depth_scale_m;
    if (a <= 0) continue;
    double b = 0, expected = a;
    if (fixed) {
      b = second.depth.data[k] * second.depth_scale_m;
    } else {
      const int u = static_cast<int>(k % width), v = static_cast<int>(k / width);
      if (!std::isfinite(rays.x(u, v))) continue;
      const Vec3 p = second_from_first * Vec3(rays.x(u, v) * a, rays.y(u, v) * a, a);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d pixel = intrinsics.Project(p);
      b = BilinearDepth(second, pixel.x(), pixel.y());
      const int mu = static_cast<int>(std::lround(pixel.x())), mv = static_cast<int>(std::lround(pixel.y()));
      if (!second.mask.data.empty() && (!second.inside(mu, mv) || second.mask.data[mv * width + mu] != 0)) continue;
      expected = p.z();
    }
    if (b <= 0 || std::abs(b - expected) > kMaxStillChangeRel * expected) continue;
    changes->push_back({static_cast<float>(expected), static_cast<float>(std::abs(b - expected))});
  }
}

}  // namespace


DepthNoise EstimateDepthNoise(const Episode& episode, const std::vector<View>& views, int query_frame) {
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
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const RayTable rays = camera.is_moving() ? RayTable::Compute(camera.intrinsics) : RayTable{};
    for (int other : others) {
      AppendStillChanges(views[c], LoadView(episode, c, other), camera.intrinsics, rays, !camera.is_moving(),
                         &changes);
    }
  }
  if (changes.size() < kMinNoiseSamples) return {};
  return FitDepthNoise(std::move(changes));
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
