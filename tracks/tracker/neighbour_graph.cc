#include "tracks/tracker/neighbour_graph.h"

#include <algorithm>
#include <map>
#include <set>

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

namespace p4d {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel>;
using DataStructure = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, DataStructure>;

}  // namespace

std::vector<std::vector<int>> DelaunayNeighbours(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<int>& group, int min_neighbours, double max_edge_m) {
  const int n = static_cast<int>(points.size());
  std::vector<std::vector<int>> neighbours(n);
  std::map<int, std::vector<int>> members;
  for (int i = 0; i < n; ++i) members[group[i]].push_back(i);
  const double max_squared = max_edge_m * max_edge_m;
  auto squared = [&](int a, int b) { return (points[a] - points[b]).squaredNorm(); };
  for (const auto& [id, indices] : members) {
    std::vector<std::set<int>> adjacent(n);
    bool triangulated = false;
    if (indices.size() >= 5) {
      std::vector<std::pair<Delaunay::Point, int>> input;
      for (int i : indices) input.emplace_back(Delaunay::Point(points[i].x(), points[i].y(), points[i].z()), i);
      const Delaunay triangulation(input.begin(), input.end());
      triangulated = triangulation.dimension() == 3;
      if (triangulated) {
        for (auto edge = triangulation.finite_edges_begin(); edge != triangulation.finite_edges_end(); ++edge) {
          const int a = edge->first->vertex(edge->second)->info(), b = edge->first->vertex(edge->third)->info();
          if (squared(a, b) > max_squared) continue;
          adjacent[a].insert(b);
          adjacent[b].insert(a);
        }
      }
    }
    for (int i : indices) {
      std::set<int> chosen = adjacent[i];
      if (static_cast<int>(chosen.size()) < min_neighbours && triangulated) {
        // Neighbours' neighbours, nearest first.
        std::vector<std::pair<double, int>> ring;
        for (int j : adjacent[i]) {
          for (int k : adjacent[j]) {
            if (k != i && !chosen.count(k)) ring.emplace_back(squared(i, k), k);
          }
        }
        std::sort(ring.begin(), ring.end());
        for (const auto& [d, k] : ring) {
          if (static_cast<int>(chosen.size()) >= min_neighbours) break;
          chosen.insert(k);
        }
      }
      if (static_cast<int>(chosen.size()) < min_neighbours) {
        std::vector<std::pair<double, int>> by_distance;
        for (int j : indices) {
          if (j != i && !chosen.count(j)) by_distance.emplace_back(squared(i, j), j);
        }
        const size_t k = std::min<size_t>(min_neighbours - chosen.size(), by_distance.size());
        std::partial_sort(by_distance.begin(), by_distance.begin() + k, by_distance.end());
        for (size_t j = 0; j < k; ++j) chosen.insert(by_distance[j].second);
      }
      std::vector<std::pair<double, int>> sorted;
      for (int j : chosen) sorted.emplace_back(squared(i, j), j);
      std::sort(sorted.begin(), sorted.end());
      for (const auto& [d, j] : sorted) neighbours[i].push_back(j);
    }
  }
  return neighbours;
}

}  // namespace p4d
