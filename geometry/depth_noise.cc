#include "geometry/depth_noise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace p4d {
namespace {

constexpr size_t kMinBinSamples = 100;      // a depth bin needs this many changes for its median
constexpr double kNoiseBin_m = 0.25;        // depth bins of the fit, metres
constexpr double kMinNoiseDepthSpan = 1.5;  // the two-term fit needs bins this far apart (far / near depth)
constexpr double kMadToSigma = 1.4826;      // median absolute deviation -> standard deviation (Gaussian)

// The median of `values` (reordered; not empty).
double Median(std::vector<float>* values) {
  std::nth_element(values->begin(), values->begin() + values->size() / 2, values->end());
  return (*values)[values->size() / 2];
}

// Depth (metres) at sub-pixel (x, y), bilinear over the 2 x 2 pixels around it; 0 when one of them has no depth or
// they straddle a depth change above kMaxStillChangeRel (an edge: interpolation would invent a surface).
double BilinearDepth(const DepthImage& depth, double scale_m, double x, double y) {
  const int u = static_cast<int>(std::floor(x)), v = static_cast<int>(std::floor(y));
  if (u < 0 || v < 0 || u + 1 >= depth.width || v + 1 >= depth.height) return 0;
  const double z00 = depth.at(u, v) * scale_m, z10 = depth.at(u + 1, v) * scale_m, z01 = depth.at(u, v + 1) * scale_m,
               z11 = depth.at(u + 1, v + 1) * scale_m;
  const double low = std::min({z00, z10, z01, z11}), high = std::max({z00, z10, z01, z11});
  if (low <= 0 || high - low > kMaxStillChangeRel * low) return 0;
  const double a = x - u, b = y - v;
  return (1 - b) * ((1 - a) * z00 + a * z10) + b * ((1 - a) * z01 + a * z11);
}

bool Masked(const LabelImage* mask, size_t k) { return mask != nullptr && mask->data[k] != 0; }

}  // namespace

void AppendStillChanges(const StillFrame& first, const StillFrame& second, const RigCamera& camera,
                        const RayTable& rays, int stride, std::vector<StillChange>* changes) {
  const bool fixed = !camera.is_moving();
  const double scale = camera.depth_scale_m;
  const Eigen::Isometry3d second_from_first = second.world_from_camera.inverse() * first.world_from_camera;
  const DepthImage& a_image = *first.depth;
  const int width = a_image.width;
  for (size_t k = 0; k < a_image.data.size(); k += stride) {
    if (Masked(first.mask, k) || Masked(second.mask, k)) continue;
    const double a = a_image.data[k] * scale;
    if (a <= 0) continue;
    double b = 0, expected = a;
    if (fixed) {
      b = second.depth->data[k] * scale;
    } else {
      const int u = static_cast<int>(k % width), v = static_cast<int>(k / width);
      if (!std::isfinite(rays.x(u, v))) continue;
      const Eigen::Vector3d p = second_from_first * Eigen::Vector3d(rays.x(u, v) * a, rays.y(u, v) * a, a);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d pixel = camera.intrinsics.Project(p);
      b = BilinearDepth(*second.depth, scale, pixel.x(), pixel.y());
      const int mu = static_cast<int>(std::lround(pixel.x())), mv = static_cast<int>(std::lround(pixel.y()));
      if (second.mask != nullptr &&
          (mu < 0 || mv < 0 || mu >= width || mv >= a_image.height || second.mask->data[mv * width + mu] != 0)) {
        continue;
      }
      expected = p.z();
    }
    if (b <= 0 || std::abs(b - expected) > kMaxStillChangeRel * expected) continue;
    changes->push_back({static_cast<float>(expected), static_cast<float>(std::abs(b - expected))});
  }
}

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
    if (values.size() < kMinBinSamples) continue;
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

}  // namespace p4d
