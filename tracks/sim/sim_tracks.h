// Simulation ground truth: point tracks from a MuJoCo model replayed through a state sequence, built the way the
// Pri4R paper builds them.
//
// Query points are sampled once, at one state (the first by default), on the surfaces of the drawn geoms that lie
// inside a cube (centred on a named body, e.g. the robot base, or on a point). Each point keeps its geom, the
// face it lies on (a mesh face, or a triangle of the primitive's tessellation — its "surface patch") with
// barycentric coordinates, and its position in the geom's frame (on the exact primitive surface). Replaying the
// states moves every point with its geom, so the same surface point is followed exactly. Per-camera visibility
// comes from rendering: a point is visible in a camera when it projects inside the image, the rendered geom at
// its pixel is its geom, and the rendered depth there matches its camera depth within a tolerance.
//
// Sampling is area-weighted and spatially even: candidates are drawn in proportion to area and then thinned by
// farthest-point selection, separately per label with a quota per label (robot / object / background).
// Labels come from bodies: robot = the subtree of a named root body, or bodies whose name starts with a prefix;
// object = any other body that can move (a joint between it and the world: free objects, drawers, doors);
// background = everything static.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/rig.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_render.h"
#include "tracks/tracks.h"

namespace p4d {

// Which bodies are the robot.
struct SimLabelOptions {
  std::string robot_root_body;  // the robot is this body's subtree (e.g. "robot_base"); empty = none
  std::string robot_prefix;     // bodies whose names start with this are robot too (e.g. "robot0_"); empty = none

  // The fields with their meaning (core/options.h): the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<std::string>{"robot_root_body", &robot_root_body, "The robot is this body's subtree (name)"});
    visit(Field<std::string>{"robot_prefix", &robot_prefix, "Bodies whose names start with this are robot too"});
  }
};

// Label of every body of `model` (PointLabel codes; the world body is background). Throws InputError when
// robot_root_body names no body.
std::vector<PointLabel> BodyLabels(const SimModel& model, const SimLabelOptions& options);

// Which states become frames (of rendered episodes and of ground-truth tracks alike).
struct SimFrameOptions {
  int first_state = 0;
  int state_stride = 1;
  int max_frames = 0;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"first_state", &first_state, "Index of the first state used, >= 0", AtLeast(0)});
    visit(Field<int>{"state_stride", &state_stride, "Use every k-th state, >= 1", AtLeast(1)});
    visit(Field<int>{"max_frames", &max_frames, "At most this many frames, 0 = all", AtLeast(0, "0 = all")});
  }
  void Check() const { CheckFields(*this, "SimFrameOptions"); }
  // The state indices used, for a sequence of `num_states`. Throws InputError when none is left.
  std::vector<int> StateIndices(int num_states) const;
};

struct SimSamplingOptions {
  int num_points = 1024;  // N_p
  uint64_t seed = 0;      // seed of the candidate draw and of the first farthest point
  // The cube that crops the scene: centred on `cube_center_body` at the sampling state, or on `cube_center_m`
  // when the body name is empty.
  std::string cube_center_body;
  std::array<double, 3> cube_center_m = {0, 0, 0};
  double cube_side_m = 1.5;
  // Shares of the points per label, summing to > 0 (normalised). A label with no surface inside the cube gets no
  // points; its share goes to the others.
  double robot_share = 0.4;
  double object_share = 0.3;
  double background_share = 0.3;
  int candidates_per_point = 16;
  int sample_frame = 0;  // index into the selected frames

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const;
};

template <typename Visit>
void SimSamplingOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"num_points", &num_points, "Query points N_p, [1, 1000000]", Between(1, 1000000)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the point sampling"});
  visit(Field<std::string>{"cube_center_body", &cube_center_body,
                           "Sampling cube centred on this body (e.g. robot base)"});
  visit(Field<std::array<double, 3>>{"cube_center_m", &cube_center_m,
                                     "Sampling cube centre x y z, world metres (no body given), finite"});
  visit(Field<double>{"cube_side_m", &cube_side_m, "Sampling cube side, metres, > 0, finite", Above(0)});
  visit(Field<double>{"robot_share", &robot_share, "Share of points on the robot, >= 0", AtLeast(0)});
  visit(Field<double>{"object_share", &object_share, "Share of points on objects, >= 0", AtLeast(0)});
  visit(Field<double>{"background_share", &background_share, "Share of points on the background, >= 0",
                      AtLeast(0)});
  visit(Field<int>{"candidates_per_point", &candidates_per_point,
                   "Area-weighted candidates per point before farthest-point thinning, [1, 1000]", Between(1, 1000)});
  visit(Field<int>{"sample_frame", &sample_frame, "Frame at which the points are sampled (query frame), >= 0",
                   AtLeast(0)});
}

struct SimVisibilityOptions {
  // A point is visible in a camera when it faces the camera, projects inside the image, the rendered geom at its
  // pixel is its geom, and the rendered depth there matches the depth of the point's tangent plane along that
  // pixel's ray (so that grazing surfaces are judged fairly) within depth_tolerance_m + depth_tolerance_rel * depth.
  double depth_tolerance_m = 0.002;
  double depth_tolerance_rel = 0.002;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"depth_tolerance_m", &depth_tolerance_m,
                        "Visibility: rendered depth within this of the point's depth, metres, >= 0", AtLeast(0)});
    visit(Field<double>{"depth_tolerance_rel", &depth_tolerance_rel,
                        "Visibility: plus this fraction of the depth, >= 0", AtLeast(0)});
  }
  void Check() const { CheckFields(*this, "SimVisibilityOptions"); }
};

// One sampled surface point.
struct SimSurfacePoint {
  int geom = -1;                              // MuJoCo geom id
  int face = -1;                              // mesh face (local to the mesh) or tessellation triangle
  std::array<float, 3> barycentric{};         // within that face
  std::array<double, 3> point_in_geom{};      // position in the geom's frame, metres (exact surface)
  std::array<double, 3> normal_in_geom{};     // outward unit surface normal there, geom frame
  PointLabel label = PointLabel::kUnknown;
};

struct SimTracksOptions {
  SimLabelOptions labels;
  SimFrameOptions frames;
  SimSamplingOptions sampling;
  SimVisibilityOptions visibility;
  SimRenderOptions render;            // image size and drawn geom groups of the visibility renders
  std::vector<std::string> cameras;  // model cameras used for visibility; empty = all

  // The fields of the nested structs and its own, flat (their names do not collect a prefix): Check(), the CLI
  // flags and the JSON of the options (stored in the tracks file, so the bundled samples hold these names).
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    render.VisitFields(visit);
    frames.VisitFields(visit);
    labels.VisitFields(visit);
    visit(Field<std::vector<std::string>>{"cameras", &cameras, "Model cameras used for visibility (default all)"});
    sampling.VisitFields(visit);
    visibility.VisitFields(visit);
  }
  void Check() const;
};

struct SimTracksSummary {
  int num_states = 0;
  int num_frames = 0;
  int num_points = 0;
  std::array<int, 4> points_per_label{};          // indexed by PointLabel code
  std::array<double, 4> surface_area_m2{};        // drawn surface area per label inside the cube (estimated)
  std::vector<std::string> cameras;
  std::vector<double> visible_fraction_per_camera;  // over all frames and points
  double visible_fraction = 0;                      // visible in at least one camera
  double max_displacement_m = 0;                    // largest motion of any point from its query position
};

struct SimTracksResult {
  Tracks tracks;  // [T, N, 3] world metres, per-camera visibility, labels, query frame = sampling frame
  std::vector<SimSurfacePoint> points;
  Rig rig;        // the cameras used (intrinsics from fovy, poses; moving cameras per frame)
  SimTracksSummary summary;
};

// Samples the points at the sampling frame (sets the model's state).
std::vector<SimSurfacePoint> SampleSurfacePoints(SimModel* model, const std::vector<PointLabel>& body_labels,
                                                 const SimSamplingOptions& options,
                                                 const SimRenderOptions& render_options,
                                                 std::array<double, 4>* area_per_label = nullptr);
// World positions of the points at the model's current state, [N, 3].
std::vector<float> SurfacePointsInWorld(const SimModel& model, const std::vector<SimSurfacePoint>& points);

// The whole stage: label, sample, replay, render for visibility.
SimTracksResult RunSimulateTracks(SimModel* model, const SimStateSequence& states, const SimTracksOptions& options,
                                  Progress* progress);

}  // namespace p4d
