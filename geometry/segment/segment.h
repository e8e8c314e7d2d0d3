// Foreground and instance masks from depth alone (`p4d segment`), for episodes without external masks (SAM and
// the like), so that the tracker gets its foreground share and its rigid parts.
//
// Foreground, per camera and frame (`foreground`):
//  - "depth": a fixed camera sees the static scene most of the time, so per pixel a high quantile of the depths it
//    records over the episode is the background's depth; a pixel clearly in front of it is foreground.
//  - "octomap": an OctoMap occupancy map of the static scene, built from the fixed cameras' background depth (or,
//    when every camera moves, from the first frames of all cameras); a pixel whose world point lies in space that
//    map saw free — not near an occupied voxel — is foreground. Occupied space that the octomap cameras later see
//    through is freed (what stood there moved away) and counts as free too. This is what segments moving (wrist)
//    cameras.
//  - "auto": depth for fixed cameras, octomap for moving ones.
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

#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/known_bodies.h"

namespace p4d {

struct SegmentOptions {
  std::string foreground = "auto";   // "depth", "octomap" or "auto" (depth for fixed, octomap for moving cameras)
  double background_quantile = 0.9;  // quantile of a pixel's valid depths taken as its background depth, (0, 1]
  double margin_m = 0.02;            // foreground: depth in front of the background by more than margin_m ...
  double margin_rel = 0.01;          // ... + margin_rel x background depth
  int max_model_frames = 100;        // depth images per camera used for the background model, [1, 10000]
  int opening_px = 1;                // radius of the morphological opening that removes specks, pixels, [0, 10]
  double min_depth_m = 0.1;          // valid depth range, metres, 0 <= min < max
  double max_depth_m = 5.0;
  double octomap_resolution_m = 0.01;  // voxel edge of the static-scene occupancy map, metres, [0.002, 0.2]
  int octomap_frames = 5;            // frames per camera inserted when every camera moves, [1, 1000]
  // Occupied static-map space that the octomap cameras later see through (what stood there has moved away) counts
  // as free: a body at rest in the frames the map was built from is foreground there too.
  bool octomap_freed = true;
  // Instances.
  bool instances = true;             // false: one foreground value (1), no clustering
  double plane_distance_m = 0.01;    // table plane: RANSAC inlier distance; foreground within it is dropped, metres, > 0
  double min_plane_fraction = 0.2;   // the plane is used when it holds at least this share of the static scene, [0, 1]
  double voxel_m = 0.005;            // foreground clouds are thinned to this voxel edge before clustering, metres, > 0
  double cluster_tolerance_m = 0.015;  // Euclidean clustering distance, metres, > voxel_m
  int min_cluster_points = 20;       // smaller clusters (in voxels) are noise and leave the foreground, >= 1
  double max_motion_m = 0.03;        // a point keeps the identity of the previous frame's nearest point within this, > 0
  // Rigidity: an instance is rigid when, at every checked frame, at least min_rigid_overlap of its registered
  // points lie within rigid_distance_m of its first frame's cloud.
  double rigid_distance_m = 0.01;    // metres, > 0
  double min_rigid_overlap = 0.6;    // [0, 1]
  int rigid_check_stride = 5;        // frames between checks, >= 1
  double known_body_distance_m = 0.01;  // a pixel within this of a known body's surface is that body, metres, > 0
  uint64_t seed = 0;                 // seed of the known bodies' surface samples
  void Check() const;
};

struct SegmentValue {
  int value = 0;
  std::string label;  // "robot" (a known body) or "object" (an instance)
  std::string body;   // the known body's name; empty for instances
  bool rigid = true;
  int first_frame = 0;      // frame index where it first appears
  int64_t pixels = 0;       // over all cameras and frames
  double rigid_overlap = 1; // instances: the rigidity check's mean overlap (1 when never checked)
};

struct SegmentSummary {
  std::vector<std::string> cameras;
  std::vector<std::string> foreground_method;     // per camera: "depth" or "octomap"
  std::vector<double> foreground_fraction;        // per camera, over all frames and pixels
  std::vector<double> background_valid_fraction;  // per camera: pixels with a background depth ("depth" only)
  int frames = 0;
  int model_frames = 0;
  bool plane_found = false;
  std::vector<double> plane;  // a, b, c, d with a x + b y + c z + d = 0, unit normal towards the cameras
  int64_t octomap_voxels = 0; // occupied leaves of the static map (0 when not built)
  int64_t octomap_freed_voxels = 0;  // occupied voxels later seen through (octomap_freed)
  std::vector<SegmentValue> values;
  int64_t dropped_small_clusters = 0;  // voxels of clusters under min_cluster_points
  int64_t dropped_plane = 0;           // foreground voxels on the table plane
};

// Writes the masks and masks.yaml under `out_folder`; `known` may be null. Throws InputError when the episode
// already has masks in `out_folder` (they are never overwritten), or for "depth" with a moving camera.
SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, KnownBodies* known,
                          const std::string& out_folder, Progress* progress);

}  // namespace p4d
