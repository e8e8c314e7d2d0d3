// Internal to the tracker: the query points of one query frame — sampled over the episode's pixels, or given — and
// what the episode's mask values say about them.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tracks/tracker/tracker.h"
#include "tracks/tracker/visibility.h"
#include "tracks/tracks.h"

namespace p4d::tracker {

// What a mask value means (masks.yaml; a value it does not list is an object of unknown body).
struct MaskValue {
  PointLabel label = PointLabel::kObject;
  std::string body;   // the model body it shows, empty when not named
  bool rigid = true;  // false: not one rigid body (an articulated robot seen as one segment): points tracked alone
};

// The episode's masks.yaml (geometry/masks_file.h) by mask value; empty without one.
std::map<int, MaskValue> ReadMaskValues(const Episode& episode);
// The label of mask value m (object when masks.yaml does not name it).
PointLabel LabelOf(const std::map<int, MaskValue>& masks, int m);

// The queries of one query frame, index-aligned.
struct QuerySet {
  std::vector<Vec3> point;       // world, metres, at the query frame
  std::vector<uint8_t> label;    // PointLabel codes
  std::vector<bool> foreground;  // robot or object (sampled: on a non-zero mask value)
  std::vector<int> segment;      // the mask value under the query, -1 = unknown

  int size() const { return static_cast<int>(point.size()); }
};

// Samples up to `num_points` queries at `query_frame` from the cameras' `views` (see tracker.h): pixels with valid
// depth away from depth edges inside the workspace, foreground_share of them on masked pixels, spread evenly in 3D
// (farthest points per class, from a seeded random subset of the candidates). Fewer come back when a class has too
// few candidates. Throws InputError naming the episode when no pixel qualifies.
QuerySet SampleQueries(const Episode& episode, const std::vector<View>& views, const TrackerOptions& options,
                       const std::map<int, MaskValue>& mask_values, int query_frame, int num_points);

// The points of `queries` at `query_frame` (every point of `queries` starts there), their labels, and no segment.
QuerySet GivenQueries(const Tracks& queries, int query_frame);

// Segments of given queries, from the query-frame masks: the mask value under the query in the cameras whose depth
// agrees with it (majority), else that of the nearest query of the same label within kSegmentSearch_m that has one.
// A foreground query that every camera seeing it (two at least) sees on the background is static scene (an object
// that never moves, say) and becomes background.
void AssignSegments(const std::vector<RegistrationView>& cameras, const DepthMargin& margin, double edge_jump_rel,
                    QuerySet* queries);
constexpr double kSegmentSearch_m = 0.03;

}  // namespace p4d::tracker
