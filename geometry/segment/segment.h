// Foreground and instance masks from depth alone (`p4d segment`), for episodes without external masks (SAM and
// the like), so that the tracker gets its foreground share and its rigid parts.
//
// Foreground, per camera and frame (`foreground`):
//  - "depth": a fixed camera sees the static scene most of the time, so per pixel a high quantile of the depths it
//    records over the episode is the background's depth; a pixel clearly in front of it is foreground. A moving
//    camera's background is the depth of reference frames reprojected with its poses (moving_background.h).
//  - "octomap": an OctoMap occupancy map of the static scene, built from the fixed cameras' background depth (or,
//    when every camera moves, from the first frames of all cameras); a pixel whose world point lies in space that
//    map saw free — not near an occupied voxel — is foreground. Occupied space that the octomap cameras later see
//    through is freed (what stood there moved away) and counts as free too. Only when asked for.
//  - "auto" (the default): depth, for fixed and moving cameras alike.
// Small specks are removed by a morphological opening.
//
// Instances (`instances`): every frame, the foreground pixels of all cameras are lifted into one world cloud; the
// table plane (PCL RANSAC on the static scene) and what lies within plane_distance_m of it are removed; the rest is
// split into Euclidean clusters (PCL). Identities are kept over time: a point takes the identity of the previous
// frame's nearest point within max_motion_m, so two bodies that touch (a gripper closing on a cube) keep their own
// identities; a cluster with no such point is a new instance. Each instance is then checked for rigidity: its
// cloud at later frames is registered (point-to-point ICP) to its cloud at its first frame, and an instance whose
// registered clouds do not overlap either way round (an articulated robot; a rigid body that comes into or goes out
// of view still overlaps one way) is marked not rigid, so the tracker tracks its points alone.
// Known bodies (`KnownBodies`, e.g. the robot from its model and joint positions): any pixel whose world point lies
// within known_body_distance_m of a body's surface at that frame gets that body's value, before clustering — this
// separates the robot from the objects it touches.
//
// Sensor holes: a pixel without depth that has depth on both sides within 3 pixels (a hole in a seen surface, not
// the edge of empty space) takes the majority value of the nearest ring of pixels around it that have depth.
//
// Output, in the episode layout: <out>/<camera>/mask/<frame>.png (0 = background; instance and body values from 1)
// and <out>/masks.yaml naming each value ({value, label, body, rigid}; docs/formats.md). Each camera's mask folder is
// written under a temporary name and renamed when all are complete, masks.yaml last; a run interrupted during the
// renames (a marker file says so) is cleaned up and done again by the next. Existing masks are never overwritten.
// Memory: the depth model keeps up to `max_model_frames` depth images per camera (16-bit); the instance step holds
// one frame's clouds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/known_bodies.h"

namespace p4d {

// Where the foreground comes from, per camera: kDepth = in front of the per-pixel background depth (fixed
// cameras; moving ones by reprojected reference depth), kOctomap = in space the static-scene occupancy map saw free
// (fixed or moving cameras), kAuto = depth.
enum class ForegroundMethod { kAuto, kDepth, kOctomap };

struct SegmentOptions {
  ForegroundMethod foreground = ForegroundMethod::kAuto;
  double background_quantile = 0.9;
  double margin_m = 0.02;  // foreground: depth in front of the background by more than margin_m ...
  double margin_rel = 0.01;  // ... + margin_rel x background depth
  int max_model_frames = 100;
  int moving_reference_frames = 8;  // a moving camera's background: reference frames spread over the episode
  int moving_window_px = 6;         // ... the nearest of its depths within this radius, pixels
  double moving_quantile = 0.25;    // ... per cell this quantile of the references' depths
  int opening_px = 1;
  double min_depth_m = 0.1;
  double max_depth_m = 5.0;
  double octomap_resolution_m = 0.01;
  int octomap_frames = 5;
  // Occupied static-map space that the octomap cameras later see through (what stood there has moved away) counts
  // as free: a body at rest in the frames the map was built from is foreground there too.
  bool octomap_freed = true;
  bool instances = true;  // false: one foreground value, no clustering
  double plane_distance_m = 0.01;
  double min_plane_fraction = 0.2;
  double voxel_size_m = 0.005;
  double cluster_tolerance_m = 0.015;
  int min_cluster_points = 20;
  int min_instance_frames = 3;  // instances seen in fewer frames are noise (a speck, a hole's rim): background
  double max_motion_m = 0.03;
  // Rigidity: an instance is rigid when, at every checked frame, at least min_rigid_overlap of its registered
  // points lie within rigid_distance_m of its first frame's cloud.
  double rigid_distance_m = 0.01;
  double min_rigid_overlap = 0.6;
  int rigid_check_stride = 5;
  double known_body_distance_m = 0.01;
  uint64_t seed = 0;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const;
};

template <typename Visit>
void SegmentOptions::VisitFields(Visit&& visit) {
  visit(EnumField<ForegroundMethod>{
      "foreground", &foreground,
      "Foreground: depth (per-pixel background; a moving camera's from reprojected reference frames), octomap "
      "(static-scene occupancy map) or auto (depth)",
      {{"auto", ForegroundMethod::kAuto}, {"depth", ForegroundMethod::kDepth}, {"octomap", ForegroundMethod::kOctomap}}});
  visit(Field<double>{"background_quantile", &background_quantile,
                      "Quantile of a pixel's valid depths taken as its background depth, (0, 1]", AboveUpTo(0, 1)});
  visit(Field<double>{"margin_m", &margin_m, "Foreground: in front of the background by more than this, metres, >= 0",
                      AtLeast(0)});
  visit(Field<double>{"margin_rel", &margin_rel, "Plus this fraction of the background depth, >= 0", AtLeast(0)});
  visit(Field<int>{"max_model_frames", &max_model_frames,
                   "Depth images per camera used for the background model, [1, 10000]", Between(1, 10000)});
  visit(Field<int>{"moving_reference_frames", &moving_reference_frames,
                   "A moving camera's background: its frames spread over the episode projected into each view, "
                   "[1, 100]", Between(1, 100)});
  visit(Field<double>{"moving_quantile", &moving_quantile,
                      "A moving camera's background: per pixel this quantile of its references' depths (low: other "
                      "viewpoints see past near surfaces; a body that moved through a few references is skipped), "
                      "[0, 1]", Between(0, 1)});
  visit(Field<int>{"moving_window_px", &moving_window_px,
                   "A moving camera's background: the nearest within this radius (the poses' error), pixels, [1, 50]",
                   Between(1, 50)});
  visit(Field<int>{"opening_px", &opening_px, "Radius of the speck-removing morphological opening, pixels, [0, 10]",
                   Between(0, 10)});
  visit(Field<double>{"min_depth_m", &min_depth_m, "Valid depth from, metres, >= 0", AtLeast(0)});
  visit(Field<double>{"max_depth_m", &max_depth_m, "Valid depth up to, metres, > min_depth_m"});
  visit(Field<double>{"octomap_resolution_m", &octomap_resolution_m,
                      "Voxel edge of the static-scene occupancy map, metres, [0.002, 0.2]", Between(0.002, 0.2)});
  visit(Field<int>{"octomap_frames", &octomap_frames,
                   "Frames per camera in the static map when every camera moves, [1, 1000]", Between(1, 1000)});
  visit(Field<bool>{"octomap_freed", &octomap_freed,
                    "Static-map space later seen through (a body moved away) counts as free; --no- keeps it occupied"});
  visit(Field<bool>{"instances", &instances,
                    "Instances: table plane removal, Euclidean clusters, identities over time, rigidity check; --no- "
                    "gives one foreground value"});
  visit(Field<double>{"plane_distance_m", &plane_distance_m,
                      "Table plane: RANSAC inlier distance; foreground within it is dropped, metres, > 0", Above(0)});
  visit(Field<double>{"min_plane_fraction", &min_plane_fraction,
                      "The plane is used when it holds at least this share of the static scene, [0, 1]",
                      Between(0, 1)});
  visit(Field<double>{"voxel_size_m", &voxel_size_m,
                      "Foreground clouds are thinned to this voxel edge before clustering, metres, > 0", Above(0)});
  visit(Field<double>{"cluster_tolerance_m", &cluster_tolerance_m,
                      "Euclidean clustering distance, metres, > voxel_size_m"});
  visit(Field<int>{"min_cluster_points", &min_cluster_points,
                   "Smaller clusters (in voxels) are noise and leave the foreground, >= 1", AtLeast(1)});
  visit(Field<int>{"min_instance_frames", &min_instance_frames,
                   "Instances seen in fewer frames are noise (their pixels return to the background), >= 1",
                   AtLeast(1)});
  visit(Field<double>{"max_motion_m", &max_motion_m,
                      "A point keeps the identity of the previous frame's nearest point within this, metres, > 0",
                      Above(0)});
  visit(Field<double>{"rigid_distance_m", &rigid_distance_m, "Rigidity check: registered point distance, metres, > 0",
                      Above(0)});
  visit(Field<double>{"min_rigid_overlap", &min_rigid_overlap, "Rigidity check: mean share within it, [0, 1]",
                      Between(0, 1)});
  visit(Field<int>{"rigid_check_stride", &rigid_check_stride, "Rigidity check: every this many frames, >= 1",
                   AtLeast(1)});
  visit(Field<double>{"known_body_distance_m", &known_body_distance_m,
                      "A pixel within this of a known body's surface (the robot) is that body, metres, > 0",
                      Above(0)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the known bodies' surface samples"});
}

struct SegmentValue {
  int value = 0;
  std::string label;  // "robot" (a known body) or "object" (an instance)
  std::string body;   // the known body's name; empty for instances
  bool rigid = true;
  int first_frame = 0;      // frame index where it first appears
  int64_t pixels = 0;       // over all cameras and frames
  int frames = 0;           // frames it appears in
  double rigid_overlap = 1; // instances: the rigidity check's mean overlap (1 when never checked)
};

struct SegmentSummary {
  std::vector<std::string> cameras;
  std::vector<std::string> foreground_method;     // per camera: "depth", "moving depth" or "octomap"
  std::vector<double> foreground_fraction;        // per camera, over all frames and pixels
  std::vector<double> background_valid_fraction;  // per camera: pixels with a background depth ("depth" only)
  int frames = 0;
  int model_frames = 0;
  bool plane_found = false;
  std::vector<double> plane;  // a, b, c, d with a x + b y + c z + d = 0, unit normal towards the cameras
  int64_t octomap_voxels = 0; // occupied leaves of the static map (0 when not built)
  int64_t octomap_freed_voxels = 0;  // occupied voxels later seen through (octomap_freed)
  // Per camera: the depth noise a moving camera's frames show against their background (0 otherwise), metres.
  std::vector<double> depth_noise_at_1m_m, depth_noise_floor_m;
  std::vector<SegmentValue> values;
  int64_t dropped_small_clusters = 0;  // voxels of clusters under min_cluster_points
  int64_t dropped_plane = 0;           // foreground voxels on the table plane
  int dropped_short_instances = 0;     // instances seen in fewer than min_instance_frames frames
};

// Writes the masks and masks.yaml under `out_folder`; `known` may be null. Throws InputError when the episode
// already has masks in `out_folder` (they are never overwritten).
SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, KnownBodies* known,
                          const std::string& out_folder, Progress* progress);

}  // namespace p4d
