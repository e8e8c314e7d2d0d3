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
constexpr size_t kMinNoiseSamples = 100;     // fewer still pixels give no estimate (and a depth bin no median)
constexpr double kNoiseBin_m = 0.25;         // depth bins of the noise model's fit, metres
constexpr double kMinNoiseDepthSpan = 1.5;   // the two-term fit needs bins this far apart (far / near depth)
constexpr int kNoiseSpreadFrames = 4;        // frames spread over the episode compared with the query frame
constexpr double kMadToSigma = 1.4826;       // median absolute deviation -> standard deviation (Gaussian)
// A tangent plane seen this obliquely (cosine to the ray) is not trusted for the expected depth.
constexpr double kMinRayCosine = 0.05;


// The median of `values` (reordered; not empty).
double Median(std::vector<float>* values) {
  std::nth_element(values->begin(), values->begin() + values->size() / 2, values->end());
  return (*values)[values->size() / 2];
}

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

DepthNoise FitDepthNoise(std::vector<StillChange> changes) {
  if (changes.empty()) return {};
  const double mad_to_sigma = kMadToSigma / std::sqrt(2.0);
  std::vector<float> ratios;
  for (const StillChange& s : changes) ratios.push_back(s.change_m / (s.depth_m * s.depth_m));
  const DepthNoise quadratic{0, Median(&ratios) * mad_to_sigma};
  std::map<int, std::vector<float>> bin_changes, bin_depths;
  for (const StillChange& s : changes) {
    const int bin = static_cast<int>(s.depth_m / kNoiseBin_m);
    bin_changes[bin].push_back(s.change_m);
    bin_depths[bin].push_back(s.depth_m);
  }
  std::vector<std::pair<double, double>> points;  // per bin (z^4, median change^2), z its median depth
  double near = std::numeric_limits<double>::max(), far = 0;
  for (auto& [bin, values] : bin_changes) {
    if (values.size() < kMinNoiseSamples) continue;
    const double z = Median(&bin_depths[bin]), m = Median(&values);
    if (m <= 0) continue;
    points.push_back({std::pow(z, 4), m * m});
    near = std::min(near, z);
    far = std::max(far, z);
  }
  if (points.size() < 2 || far < kMinNoiseDepthSpan * near) return quadratic;
  // Weighted least squares of m^2 = a + c z^4 with weights 1 / m^4 (relative error), then the sign constraints.
  double saa = 0, sac = 0, scc = 0, sa = 0, sc = 0;
  for (const auto& [z4, m2] : points) {
    const double w = 1 / (m2 * m2);
    saa += w;
    sac += w * z4;
    scc += w * z4 * z4;
    sa += w * m2;
    sc += w * m2 * z4;
  }
  const double det = saa * scc - sac * sac;
  double a = det > 0 ? (sa * scc - sc * sac) / det : -1, c = det > 0 ? (saa * sc - sac * sa) / det : -1;
  if (a < 0 || c < 0) {  // one term alone: the better of the two
    const double a_only = sa / saa, c_only = sc / scc;
    double err_a = 0, err_c = 0;
    for (const auto& [z4, m2] : points) {
      err_a += std::pow((m2 - a_only) / m2, 2);
      err_c += std::pow((m2 - c_only * z4) / m2, 2);
    }
    a = err_a < err_c ? a_only : 0;
    c = err_a < err_c ? 0 : c_only;
  }
  return {std::sqrt(a) * mad_to_sigma, std::sqrt(c) * mad_to_sigma};
}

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
  const bool clean = margin.noise.clean();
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
