// Ground truth for real recordings of a static scene (`p4d gt static`): with the cameras' poses known (a mocap
// system, a calibrated rig), a query's world point is where its query frame's depth puts it, it stays there, and it
// is visible in a camera and frame where it projects inside the image onto depth that agrees with its own distance
// (within depth_tolerance_m + depth_tolerance_rel x z). The tolerance absorbs the sensor's noise and the poses'
// error; points hidden behind something nearer, outside the image or on a sensor hole are not visible. What it
// cannot know: a surface that moved (the scene must be static) and a point seen on a surface the tolerance
// confuses with another one behind it.
#pragma once

#include <cstdint>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "tracks/tracks.h"

namespace p4d {

struct StaticGroundTruthOptions {
  int num_points = 256;
  int query_frame = 0;
  uint64_t seed = 0;
  double min_depth_m = 0.1;
  double max_depth_m = 5.0;
  double depth_tolerance_m = 0.01;
  double depth_tolerance_rel = 0.01;
  double edge_jump_rel = 0.03;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"num_points", &num_points, "Queries sampled at the query frame (ignored with given queries), "
                                                "[1, 100000]", Between(1, 100000)});
    visit(Field<int>{"query_frame", &query_frame, "Frame index of the sampled queries, >= 0", AtLeast(0)});
    visit(Field<uint64_t>{"seed", &seed, "Seed of the query sampling"});
    visit(Field<double>{"min_depth_m", &min_depth_m, "Valid depth from, metres, >= 0", AtLeast(0)});
    visit(Field<double>{"max_depth_m", &max_depth_m, "Valid depth up to, metres, > min_depth_m"});
    visit(Field<double>{"depth_tolerance_m", &depth_tolerance_m,
                        "Visible where the observed depth is within this of the point's, metres, >= 0", AtLeast(0)});
    visit(Field<double>{"depth_tolerance_rel", &depth_tolerance_rel, "Plus this fraction of the depth, >= 0",
                        AtLeast(0)});
    visit(Field<double>{"edge_jump_rel", &edge_jump_rel,
                        "Queries are not sampled on depth edges: a 3x3 depth range above this x depth, > 0",
                        Above(0)});
  }
  void Check() const;
};

struct StaticGroundTruthInput {
  const Episode& episode;
  // Given queries: their points at their query frames (their labels kept). Null: sampled (see the options).
  const Tracks* queries = nullptr;
};

struct StaticGroundTruthSummary {
  int frames = 0;
  int points = 0;
  std::vector<double> visible_fraction_per_camera;
  double visible_fraction = 0;
  // Why a (camera, frame, point) was not visible, counted over all of them.
  struct Hidden {
    int64_t outside_image = 0;  // behind the camera or projected outside the image
    int64_t no_depth = 0;       // onto a sensor hole (no depth at the pixel)
    int64_t nearer = 0;         // onto depth nearer than the point's by more than the tolerance (occluded)
    int64_t farther = 0;        // onto depth farther than the point's by more than the tolerance
  } hidden;
};

struct StaticGroundTruthResult {
  Tracks tracks;  // labels background (sampled); per-camera visibility
  StaticGroundTruthSummary summary;
};

// Throws InputError for bad options, a query frame outside the episode, or a query frame without valid depth.
StaticGroundTruthResult RunStaticGroundTruth(const StaticGroundTruthInput& input,
                                             const StaticGroundTruthOptions& options, Progress* progress);

// The moving-scene view of a static scene's ground truth (`p4d gt moving-scene`): the camera `camera` of `episode`
// declared fixed, so that the scene moves through its images as the camera moved. Each point at frame t is
// camera_from_world(t) x its world point (the world becomes that camera's frame at every frame), its visibility the
// same, and every point gets `label` (not background: a tracker must follow it rather than hold it still).
Tracks StaticTracksInCamera(const Tracks& static_tracks, const Episode& episode, int camera, PointLabel label);

}  // namespace p4d
