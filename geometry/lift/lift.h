// Lifting RGB-D frames to world points.
//
// Each valid depth pixel becomes the point depth_m * ray(u, v) in the camera frame (rays precomputed per camera,
// see RayTable), transformed by the camera's world_from_camera at that frame. Pixels are skipped when their depth
// is 0 (no depth), outside [min_depth_m, max_depth_m], at a depth discontinuity (flying pixels: the sensor mixes
// foreground and background there and produces points floating in between), or outside the workspace crop box.
// Every skipped pixel is counted by reason in the summary. The cameras of a frame are fused into one cloud, which
// can be voxel-downsampled (PCL VoxelGrid: centroid position and mean colour per voxel, majority label).
// Colour images must be registered to the depth images (same pixel grid), as the episode format requires.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/camera.h"
#include "geometry/episode.h"
#include "geometry/image.h"
#include "geometry/point_cloud.h"

namespace p4d {

struct LiftOptions {
  double min_depth_m = 0.1;
  double max_depth_m = 10.0;
  // Flying-pixel filter: a pixel is dropped when a 4-neighbour with depth differs from it by more than this
  // fraction of its depth.
  double flying_pixel_max_jump = 0.03;
  double voxel_size_m = 0.0;
  // Axis-aligned workspace crop box in the world frame, metres; points outside are dropped. The default keeps all.
  std::array<double, 3> crop_min_m = {-std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity()};
  std::array<double, 3> crop_max_m = {std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::infinity()};
  std::vector<std::string> cameras;  // empty = all cameras of the rig
  bool use_masks = true;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"min_depth_m", &min_depth_m, "Nearest depth kept, metres, >= 0", AtLeast(0)});
    visit(Field<double>{"max_depth_m", &max_depth_m, "Farthest depth kept, metres, > min_depth_m"});
    visit(Field<double>{"flying_pixel_max_jump", &flying_pixel_max_jump,
                        "Drop pixels whose depth differs from a 4-neighbour by more than this fraction of their "
                        "depth; [0, 1], 0 = off",
                        Between(0, 1)});
    visit(Field<double>{"voxel_size_m", &voxel_size_m, "Voxel-grid downsampling edge, metres; 0 = off",
                        AtLeast(0, "0 = off")});
    visit(Field<std::array<double, 3>>{"crop_min_m", &crop_min_m,
                                       "Workspace crop box minimum corner x y z, world metres (default: none)"});
    visit(Field<std::array<double, 3>>{"crop_max_m", &crop_max_m,
                                       "Workspace crop box maximum corner x y z, world metres (default: none)"});
    visit(Field<std::vector<std::string>>{"cameras", &cameras, "Cameras to lift (default: all)"});
    visit(Field<bool>{"use_masks", &use_masks,
                      "Attach the episode's mask values as point labels when every lifted camera has masks; --no- "
                      "leaves them out"});
  }
  // Throws InputError "LiftOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

// Why pixels were or were not lifted. All counts are pixels.
struct LiftCounts {
  int64_t pixels = 0;        // pixels looked at
  int64_t no_depth = 0;      // depth 0
  int64_t out_of_range = 0;  // depth outside [min_depth_m, max_depth_m]
  int64_t no_ray = 0;        // pixel outside the lens model's invertible field of view
  int64_t flying = 0;        // dropped by the flying-pixel filter
  int64_t cropped = 0;       // outside the crop box
  int64_t lifted = 0;        // became points

  LiftCounts& operator+=(const LiftCounts& other);
};

// Lifts one depth image (and its colour and optional mask, both may be null) into `cloud`, appending. `rays` must
// have the depth image's size. Labels are appended only when `mask` is given.
void LiftDepthImage(const DepthImage& depth, const RayTable& rays, double depth_scale_m,
                    const Eigen::Isometry3d& world_from_camera, const LiftOptions& options, const ColorImage* color,
                    const LabelImage* mask, PointCloud* cloud, LiftCounts* counts);

// Voxel-grid downsampling (PCL). Throws InputError when the voxel is too small for the cloud's extent.
PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_size_m);

struct LiftInput {
  const Episode* episode = nullptr;  // not owned; must outlive the call
  std::vector<int> frame_indices;    // frame indices (not numbers) to lift and fuse, each in [0, num_frames)
};

struct LiftSummary {
  std::vector<std::string> cameras;       // lifted cameras
  std::vector<LiftCounts> per_camera;     // same order, summed over frames
  int frames = 0;                         // frames lifted
  int64_t points_before_downsampling = 0;
  int64_t points = 0;                     // points in the result
};

struct LiftResult {
  PointCloud cloud;
  LiftSummary summary;
};

// Lifts and fuses the given frames of all selected cameras. Throws InputError for bad options, unknown camera
// names, or bad images (named by LoadFrame).
LiftResult RunLift(const LiftInput& input, const LiftOptions& options, Progress* progress);

}  // namespace p4d
