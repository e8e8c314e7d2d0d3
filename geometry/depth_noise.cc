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
