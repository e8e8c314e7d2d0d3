// The multi-view 3D point tracker (`p4d track`, `p4d annotate`).
//
// Queries: N points per query frame (one or several frames), sampled over pixels with valid depth away from depth
// edges in every camera, a foreground share from the episode's masks (mask value != 0), spatially even in 3D
// (farthest-point selection per class), inside the workspace box; or given: the points of a tracks file (e.g. the
// ground truth, so that `p4d eval` can score the result) or user pixels (camera, frame, u, v) lifted with depth.
// Points are tracked forward and backward from their own query frame.
//
// Rigid parts (instance masks: a rendered episode's per-body masks, SAM-like per-object masks, `p4d segment`'s
// instances, named by the episode's masks.yaml): the foreground queries of one mask value move as one rigid body,
// unless masks.yaml marks the value `rigid: false`. Per frame and part:
//  - pyramidal Lucas-Kanade flow of up to flow_points_per_part of its points per camera, from a constant-velocity
//    prediction, with a forward-backward check started from the same prediction; each result is matched again
//    against the point's query-frame appearance (drift control; a correction of at most max_template_shift_px);
//    results are lifted with edge-aware depth and kept when the depth is within part_depth_gate_m of the
//    prediction's and the pixel carries the part's mask value;
//  - a robust rigid fit to those 3D observations, then Gauss-Newton on the part's pose with the flow observations
//    and the point-to-plane distances of a model of the part (its masked depth at the query frame) to its masked
//    depth in every camera (projective association, coarse to fine);
//  - lost (the posed model mostly lands off the part's depth although the part is in view): re-found by ICP of the
//    model onto the part's masked depth, from the prediction and from the data's centroid, keeping the candidate
//    with the most agreeing surface.
// With the robot's model (TrackerInput::robot) robot parts are instead posed by forward kinematics from the episode's
// joint positions (proprio.csv). Points without a part (no masks, masks that merge bodies, --parts none) are
// tracked alone: each camera's flow continues from where it found the point in its own image (not from the world
// position's projection, which the poses' error would shift), is lifted with the depth and fused by a
// constant-velocity Kalman filter per point that averages the depth noise (point_filter.h); a local-rigidity
// correction against their neighbours in the query points' Delaunay graph (CGAL); when no camera sees them they
// stay where they were. With follow_motion (a fixed camera before a moving scene) they follow the image instead:
// dense flow (DIS) moves each textured point, lifted with the depth where it lands; the rigid motion of the nearest
// observed points from the query frame moves the others and replaces observations that slipped; visible where the
// point lands on depth that agrees with it (follow.h); the depth noise is at least the sensor's quantisation (where
// the scene moves, still surfaces are few). Background queries (mask 0) stay still in the world, also when cameras
// move (their per-frame poses are known).
// Visibility, per camera and frame, is geometric: the point faces the camera (normal from the query-frame depth,
// rotating with its part), projects inside the image onto its own mask value, and onto depth that matches the
// point's tangent plane along the pixel's ray within depth_margin_m + depth_margin_rel x z + 3 sigma(z), where
// sigma(z) is the depth noise, floor and z^2 term (given, or estimated from still surfaces of fixed and moving
// cameras: visibility.h; with follow_motion never below step / sqrt(12) of the depth's quantisation). A pixel
// without depth (a sensor hole)
// keeps the camera's previous verdict. This is also how a point is re-acquired after an occlusion.
// Memory streams: two frames per camera and the query-frame images are held, besides the tracks arrays.
// Limits: a tracked part whose motion neither its texture nor its shape reveals (a smooth cylinder turning about
// its axis, a uniform beam sliding along itself) cannot be followed along that motion — for the robot,
// the robot model (TrackerInput::robot, --robot-model) removes the problem.
// Code: RunTrack (tracker.cc) runs one FrameTracker (frame_tracker.h, a member function per stage) per query frame
// and merges them; queries.h samples the queries, part_fit.h fits and re-finds parts, visibility.h holds the depth
// margins, the noise estimate and the visibility test, normals.h the depth normals, view.h a camera's frame.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/known_bodies.h"
#include "tracks/tracks.h"

namespace p4d {

// Rigid parts: kMasks = the foreground queries of one mask value move as one rigid body (instance masks: a rendered
// episode's per-body masks, SAM-like per-object masks); kNone = every point is tracked alone; kAuto = kMasks when
// every camera has masks and the episode has a masks.yaml naming its mask values, else kNone.
enum class PartsMode { kAuto, kMasks, kNone };
// Whether points tracked alone follow image motion (follow.h): kAuto = where the episode has no masks (every point is
// then alone; with masks the parts carry the motion), kOn, kOff.
enum class FollowMode { kAuto, kOn, kOff };

struct TrackerOptions {
  int num_points = 1024;
  uint64_t seed = 0;
  double foreground_share = 0.75;
  // Frames at which queries are sampled; num_points is split evenly between them (so that objects that appear
  // later get points too). Given queries keep their own query frames.
  std::vector<int> query_frames = {0};
  double min_depth_m = 0.1;
  double max_depth_m = 5.0;
  double edge_jump_rel = 0.03;
  std::array<double, 3> workspace_min_m = {-std::numeric_limits<double>::infinity(),
                                           -std::numeric_limits<double>::infinity(),
                                           -std::numeric_limits<double>::infinity()};
  std::array<double, 3> workspace_max_m = {std::numeric_limits<double>::infinity(),
                                           std::numeric_limits<double>::infinity(),
                                           std::numeric_limits<double>::infinity()};
  int lk_window_px = 15;
  int lk_levels = 3;
  double max_fb_error_px = 1.0;
  // Depth consistency: |observed - predicted| <= margin + rel x depth. Tight margins matter most for 3D-AJ: loose
  // ones call points on hidden faces visible (tuned on the MuJoCo samples: 3 mm + 0.3 %).
  double depth_margin_m = 0.003;
  double depth_margin_rel = 0.003;
  // Depth noise of the sensor, sigma(z) = sqrt(floor^2 + (at_1m x z^2)^2) (visibility.h); every depth margin widens
  // by 3 sigma. Estimated from the still surfaces of the query frame and other frames unless given.
  double depth_noise_at_1m_m = -1;
  double depth_noise_floor_m = -1;
  // Points tracked alone lean on their neighbours in the query points' Delaunay graph (neighbour_graph.h) of their
  // class: at least `neighbours` of them (topped up by distance), no edge longer than max_neighbour_distance_m.
  int neighbours = 8;
  double max_neighbour_distance_m = 0.05;
  double rigidity_tolerance_m = 0.01;
  // Background queries (outside the foreground masks) stay where they are in the world (fixed or moving cameras);
  // only their visibility is tracked. Needs masks (or labelled query tracks).
  bool static_background = true;
  double still_px = 0.5;
  // Points tracked alone: a constant-velocity Kalman filter per point averages the noise of its per-frame lifts
  // (point_filter.h); its process noise, the velocity change a point may make per frame, metres per frame.
  double point_acceleration_m = 0.002;
  // Points tracked alone are also matched against their appearance at the camera's last keyframe, one every
  // keyframe_interval frames (0 = the query frame's templates only).
  int keyframe_interval = 10;
  // LK window of points tracked alone, pixels, odd: smaller than the parts' — a point's neighbourhood on another
  // surface moves differently when the camera moves (measured: real sequence 36.9 -> 43.1 3D-AJ from 15 to 9 px,
  // render points alone pick 57.7 -> 62.6; parts lose with it, 82.4 -> 82.0 on the pick).
  int point_lk_window_px = 9;
  // Points tracked alone follow the image (tracks/tracker/follow.h): by default where the episode has no masks. On
  // the moving-scene benchmark (a fixed camera before a moving scene) it lifts 3D-AJ from 6.7 to 61 (naive flow
  // 29.4); with the real poses and the static prior off 43.1 -> 50.5; points alone on renders (--parts none) pick
  // 62.6 -> 68.7, drawer 47.6 -> 51.6. With masks the parts carry the motion and following the few points alone
  // costs (pick 82.4 -> 81.0, with the robot model 90.5 -> 88.1), so auto leaves them as they were.
  FollowMode follow_motion = FollowMode::kAuto;
  // follow_motion: a point is observed where the smaller eigenvalue of its 15-pixel structure tensor (OpenCV's
  // cornerMinEigenVal, grey levels / 255 squared, as Lucas-Kanade's minEigThreshold) reaches follow_min_texture and
  // the dense flow returns within follow_fb_error_px; otherwise it takes the rigid motion of its follow_neighbours
  // nearest observed points (same class), as does an observation farther than follow_rigidity_m from that motion.
  // Measured on the moving-scene benchmark: texture 2e-5 / 1e-4 / 2e-4 -> 3D-AJ 51.7 / 56.2 / 56.5 (earlier
  // variant); neighbours 32 / 64 / 128 -> 53.0 / 57.1 / 57.4; rigidity 0.04 / 0.01 / 0.005 m -> 57.0 / 59.1 / 61.0.
  double follow_min_texture = 1e-4;
  double follow_fb_error_px = 0.35;
  int follow_neighbours = 128;
  double follow_rigidity_m = 0.005;
  PartsMode parts = PartsMode::kAuto;
  int flow_points_per_part = 32;
  // A part's flow result is kept when its depth is within part_depth_gate_m of the prediction's (or the depth
  // margin, if larger): a prediction of an accelerating part is centimetres off; the mask check and the robust fit
  // do the rest.
  double part_depth_gate_m = 0.05;
  double part_inlier_m = 0.005;
  double min_part_spread_m = 0.005;
  // Each part is also registered to its masked depth in every camera each frame (point-to-plane, with the flow):
  // surface_points model points per part from the query frame, associated within surface_max_distance_m,
  // surface_iterations Gauss-Newton steps.
  int surface_points = 400;
  double surface_max_distance_m = 0.02;
  int surface_iterations = 8;
  // Drift control: every step, each point is also matched (Lucas-Kanade from the predicted pixel) against its
  // appearance in the query frame of that camera, starting from the frame-to-frame flow's result.
  bool templates = true;
  double max_template_error = 25;
  double max_template_shift_px = 3;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const;
};

template <typename Visit>
void TrackerOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"num_points", &num_points, "N_p queries sampled (ignored with given queries), [1, 100000]",
                   Between(1, 100000)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the query sampling"});
  visit(Field<double>{"foreground_share", &foreground_share, "Share of queries on masked pixels, [0, 1]",
                      Between(0, 1)});
  visit(Field<std::vector<int>>{"query_frames", &query_frames,
                                "Frames at which queries are sampled (the points are split evenly between them)",
                                AtLeast(0)});
  visit(Field<double>{"min_depth_m", &min_depth_m, "Valid depth from, metres, >= 0", AtLeast(0)});
  visit(Field<double>{"max_depth_m", &max_depth_m, "Valid depth up to, metres, > min_depth_m"});
  visit(Field<double>{"edge_jump_rel", &edge_jump_rel,
                      "Depth edge: a pixel's 3x3 depth range above this x its depth, > 0", Above(0)});
  visit(Field<std::array<double, 3>>{"workspace_min_m", &workspace_min_m, "Workspace box minimum x y z, world metres"});
  visit(Field<std::array<double, 3>>{"workspace_max_m", &workspace_max_m, "Workspace box maximum x y z, world metres"});
  visit(Field<int>{"lk_window_px", &lk_window_px, "Lucas-Kanade window, odd pixels, [5, 61]", Between(5, 61)});
  visit(Field<int>{"lk_levels", &lk_levels, "Pyramid levels, [0, 6]", Between(0, 6)});
  visit(Field<double>{"max_fb_error_px", &max_fb_error_px, "Forward-backward error limit, pixels, > 0", Above(0)});
  visit(Field<double>{"depth_margin_m", &depth_margin_m, "Depth consistency margin, metres, >= 0", AtLeast(0)});
  visit(Field<double>{"depth_margin_rel", &depth_margin_rel, "Plus this fraction of the depth, >= 0", AtLeast(0)});
  visit(Field<double>{"depth_noise_at_1m_m", &depth_noise_at_1m_m,
                      "Depth noise sigma at 1 m (the term growing with depth^2), metres; margins widen by 3 sigma; "
                      "-1 = estimate it from still surfaces (the query frame against the next and four spread frames, "
                      "moving cameras through their poses)"});
  visit(Field<double>{"depth_noise_floor_m", &depth_noise_floor_m,
                      "Depth noise floor (the term that does not shrink near the camera, e.g. pose error), metres; "
                      "-1 = estimated with depth_noise_at_1m_m (0 when that is given)"});
  visit(Field<int>{"neighbours", &neighbours, "Points tracked alone: at least this many Delaunay-graph neighbours, "
                                              "[3, 64]", Between(3, 64)});
  visit(Field<double>{"max_neighbour_distance_m", &max_neighbour_distance_m,
                      "Points tracked alone: no neighbour farther than this, metres, > 0", Above(0)});
  visit(Field<double>{"rigidity_tolerance_m", &rigidity_tolerance_m,
                      "Updates off their neighbours' rigid motion by more are replaced by it, metres (0 = off)",
                      AtLeast(0, "0 = off")});
  visit(Field<bool>{"static_background", &static_background,
                    "Background queries stay still in the world (with masks or labelled queries); --no- tracks them"});
  visit(Field<double>{"still_px", &still_px, "Flow below this keeps a point where it was, pixels, >= 0", AtLeast(0)});
  visit(Field<int>{"point_lk_window_px", &point_lk_window_px,
                   "LK window of points tracked alone (the parts' is lk_window_px), pixels, odd, [5, 61]",
                   Between(5, 61)});
  visit(Field<int>{"keyframe_interval", &keyframe_interval,
                   "Points tracked alone: a keyframe every this many frames, whose appearance they are matched "
                   "against besides the query frame's (drift control; 0 = none), frames, [0, 1000]",
                   Between(0, 1000)});
  visit(Field<double>{"point_acceleration_m", &point_acceleration_m,
                      "Points tracked alone: the velocity change a point may make per frame (the filter's process "
                      "noise; smaller averages the depth noise more, larger follows sudden motion sooner), metres per "
                      "frame, > 0", Above(0)});
  visit(EnumField<FollowMode>{"follow_motion", &follow_motion,
                              "Points tracked alone follow the image (dense flow and depth where textured, their "
                              "neighbours' rigid motion elsewhere): auto (where the episode has no masks), on, off",
                              {{"auto", FollowMode::kAuto}, {"on", FollowMode::kOn}, {"off", FollowMode::kOff}}});
  visit(Field<double>{"follow_min_texture", &follow_min_texture,
                      "follow_motion: a point is observed where its structure tensor's smaller eigenvalue (15 px "
                      "window) reaches this, >= 0", AtLeast(0)});
  visit(Field<double>{"follow_fb_error_px", &follow_fb_error_px,
                      "follow_motion: dense flow's forward-backward error limit, pixels, > 0", Above(0)});
  visit(Field<int>{"follow_neighbours", &follow_neighbours,
                   "follow_motion: observed neighbours whose rigid motion moves the unobserved, [3, 10000]",
                   Between(3, 10000)});
  visit(Field<double>{"follow_rigidity_m", &follow_rigidity_m,
                      "follow_motion: an observation farther than this from its neighbours' rigid motion takes it, "
                      "metres, > 0", Above(0)});
  visit(EnumField<PartsMode>{"parts", &parts,
                             "Rigid parts: masks (each mask value is one rigid body), none (points alone), auto "
                             "(masks when every camera has masks and the episode a masks.yaml)",
                             {{"auto", PartsMode::kAuto}, {"masks", PartsMode::kMasks}, {"none", PartsMode::kNone}}});
  visit(Field<int>{"flow_points_per_part", &flow_points_per_part,
                   "Points of a rigid part flowed per camera and frame, 0 = all", AtLeast(0, "0 = all")});
  visit(Field<double>{"part_depth_gate_m", &part_depth_gate_m,
                      "A part's flow result is kept when its depth is within this of the prediction, metres, >= 0",
                      AtLeast(0)});
  visit(Field<double>{"part_inlier_m", &part_inlier_m, "Robust part fit: inlier distance floor, metres, > 0",
                      Above(0)});
  visit(Field<double>{"min_part_spread_m", &min_part_spread_m,
                      "Parts whose inliers spread less off a line update their translation only, metres, >= 0",
                      AtLeast(0)});
  visit(Field<int>{"surface_points", &surface_points,
                   "Model points per part registered to its masked depth each frame (0 = flow only), [0, 100000]",
                   Between(0, 100000)});
  visit(Field<double>{"surface_max_distance_m", &surface_max_distance_m,
                      "Registration association distance, metres, > 0", Above(0)});
  visit(Field<int>{"surface_iterations", &surface_iterations, "Registration Gauss-Newton steps, [1, 100]",
                   Between(1, 100)});
  visit(Field<bool>{"templates", &templates,
                    "Match points against their query-frame appearance (drift control); --no- turns it off"});
  visit(Field<double>{"max_template_error", &max_template_error,
                      "Template matches with a larger mean absolute grey difference are rejected, grey levels, > 0",
                      Above(0)});
  visit(Field<double>{"max_template_shift_px", &max_template_shift_px,
                      "Largest correction a template match may make to the flow's result, pixels, > 0", Above(0)});
}

struct TrackerSummary {
  int frames = 0;
  int points = 0;
  std::vector<int> query_frames;  // the query frames tracked from, ascending
  int foreground_points = 0;
  std::vector<std::string> cameras;
  std::vector<double> visible_fraction_per_camera;
  double visible_fraction = 0;
  int64_t flow_rejected = 0;      // forward-backward or LK failures
  int64_t occluded = 0;           // observed depth in front of the prediction
  int64_t slipped = 0;            // observed depth behind the prediction
  int64_t reacquired = 0;         // (camera, point) pairs seen again after being lost
  int64_t unseen_held = 0;        // (frame, point) pairs of points alone no camera observed: kept where they were
  int64_t rigidity_corrected = 0; // (frame, point) updates replaced by their neighbours' rigid motion
  int64_t filter_restarts = 0;    // (frame, point) observations of points alone outside their filter's gate
  // follow_motion: (frame, point) pairs of points alone observed by dense flow and depth (and kept), and moved by
  // their neighbours' rigid motion instead (unobserved; observations that slipped count as rigidity_corrected).
  int64_t followed_observed = 0;
  int64_t followed_by_neighbours = 0;
  int parts = 0;                  // rigid parts (mask values with foreground queries)
  int kinematic_parts = 0;        // parts posed by the robot model's kinematics (TrackerInput::robot)
  int64_t kinematic_part_frames = 0;
  int joined_parts = 0;           // queries hidden at the query frame that move with the nearest part
  int64_t part_fits_rigid = 0;    // (frame, part) poses fitted (flow and depth registration)
  // (frame, part) flow fits that could fit the translation only (few or collinear points).
  int64_t part_fits_translation = 0;
  int64_t part_relocalised = 0;   // (frame, part) pairs re-found from the part's masked depth after being lost
  int64_t part_frames_held = 0;   // (frame, part) pairs without any observation: the pose is kept
  int64_t template_matched = 0;   // (frame, camera, point) query-template matches accepted
  int64_t template_rejected = 0;  // ... rejected (LK failure or appearance error)
  int64_t off_segment = 0;        // flow results that landed on another mask value
  double depth_noise_at_1m_m = 0;  // the depth noise used (estimated or given), metres at 1 m
  double depth_noise_floor_m = 0;  // ... and its floor, metres
  double background_drift_m = 0;  // mean distance of background queries (mask 0) from their start, last frame
};

struct TrackerResult {
  Tracks tracks;
  TrackerSummary summary;
};

struct TrackerInput {
  const Episode& episode;
  // Given queries (e.g. a ground-truth tracks file, or PixelQueriesToTracks): its points at their query frames are
  // the queries, in its order, and the result has its shape. Null: `options` sample them.
  const Tracks* queries = nullptr;
  // The robot's bodies posed from the episode's joint positions (tracks/sim/robot_kinematics.h, the CLI's
  // --robot-model), or null. Robot parts (label robot in masks.yaml) whose body it poses are posed by it instead of
  // tracked — the robot's geometry and joint states are known. Objects are always tracked.
  PosedBodies* robot = nullptr;
};

// Tracks the episode. Points are tracked forward and backward from their own query frame (one pass per distinct
// query frame).
TrackerResult RunTrack(const TrackerInput& input, const TrackerOptions& options, Progress* progress);

// A user's query — the TAPVid `queries_xyt` idea: the surface seen at pixel (u, v) of `camera` at frame `frame`.
struct PixelQuery {
  std::string camera;
  int frame = 0;
  double u = 0, v = 0;  // pixels (OpenCV convention: the centre of the top-left pixel is (0, 0))
};

// Reads a CSV of `camera,frame,u,v` rows (an optional header row `camera,frame,u,v`; '#' comments). Throws
// InputError naming the file and line for a malformed row or an empty file.
std::vector<PixelQuery> ReadPixelQueries(const std::string& path);

// The queries lifted with the camera's depth at their frame into a tracks object (every frame holds the query
// position; label from the episode's masks when it has them: background for mask 0, else the masks.yaml label).
// Throws InputError naming `source` and the query for an unknown camera, a frame outside the episode, a pixel
// outside the image, or no depth at the pixel.
Tracks PixelQueriesToTracks(const Episode& episode, const std::vector<PixelQuery>& pixel_queries,
                            const std::string& source);

}  // namespace p4d
