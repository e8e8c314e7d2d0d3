// The neighbourhood graph of the query points (CGAL's 3D Delaunay triangulation), used by the tracker for the
// points it tracks alone: their local-rigidity check and, when no camera sees a point, the rigid motion of its
// visible neighbours.
//
// Delaunay neighbours surround a point on every side (its natural neighbours) where the k nearest may all lie on
// one side of it, which makes the local rigid fit better conditioned; the graph is also the standard one of
// as-rigid-as-possible deformation. Points are only connected within their group (class and segment: the robot's
// points never lean on the table's). Edges longer than max_edge_m (across a gap, along the hull) are dropped; a
// point left with fewer than min_neighbours neighbours is topped up with its nearest points of the group by way of
// its neighbours' neighbours, then by distance. Groups of fewer than five points, or flat or collinear ones (no 3D
// triangulation), use the nearest points alone.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace p4d {

// Per point, its neighbours' indices (never itself), nearest first. `group[i]` is the point's group id.
std::vector<std::vector<int>> DelaunayNeighbours(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<int>& group, int min_neighbours, double max_edge_m);

}  // namespace p4d
