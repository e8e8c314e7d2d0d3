// Farthest-point selection: `count` of `points` spread as evenly as possible (each next point the one farthest
// from those chosen), the first one drawn from `random`. O(count x points). Internal to tracks/.
#pragma once

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/random.h"

namespace p4d {

inline std::vector<size_t> FarthestPoints(const std::vector<Eigen::Vector3d>& points, size_t count, Random* random) {
  std::vector<size_t> chosen;
  if (points.empty() || count == 0) return chosen;
  count = std::min(count, points.size());
  std::vector<double> distance(points.size(), std::numeric_limits<double>::infinity());
  size_t next = static_cast<size_t>(random->Uniform() * points.size());
  for (size_t k = 0; k < count; ++k) {
    chosen.push_back(next);
    const Eigen::Vector3d p = points[next];
    size_t best = 0;
    double best_distance = -1;
    for (size_t i = 0; i < points.size(); ++i) {
      distance[i] = std::min(distance[i], (points[i] - p).squaredNorm());
      if (distance[i] > best_distance) {
        best_distance = distance[i];
        best = i;
      }
    }
    next = best;
  }
  return chosen;
}

}  // namespace p4d
