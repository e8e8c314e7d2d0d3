// An analytic RGB-D scene with exact ground truth, for samples, tests and benchmarks.
//
// A textured table top (z = 0, 1.2 m x 0.9 m, world z up; nothing beyond it, so depth 0 there), a textured box that slides and turns on it ("object") and a textured
// sphere that moves above it ("robot" stand-in), seen by 1-3 fixed cameras. Images are ray-cast exactly: depth is
// the z-depth of the first surface hit along each pixel's ray (through the camera's distortion model), quantised to
// the depth scale; masks hold the instance id (0 table, 1 box, 2 sphere). Ground-truth tracks follow surface points
// sampled at frame 0 through the rigid motion of their body, with per-camera visibility from a ray cast to the
// point. This is not a physics simulation (MuJoCo scenes come later); it exists because its answers are exact.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "geometry/rig.h"

namespace p4d {

struct SyntheticSceneOptions {
  int width = 320;
  int height = 240;
  int num_frames = 10;
  int num_cameras = 2;  // fixed cameras; camera 1 has lens distortion
  double fov_x_deg = 60.0;
  double depth_scale_m = 1e-4;
  int num_track_points = 256;
  uint64_t seed = 0;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON of the
  // options (stored in the episode and its tracks file).
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const { CheckFields(*this, "SyntheticSceneOptions"); }
};

template <typename Visit>
void SyntheticSceneOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"width", &width, "Image width, pixels, [16, 4096]", Between(16, 4096)});
  visit(Field<int>{"height", &height, "Image height, pixels, [16, 4096]", Between(16, 4096)});
  visit(Field<int>{"num_frames", &num_frames, "Number of frames, [1, 10000]", Between(1, 10000)});
  visit(Field<int>{"num_cameras", &num_cameras, "Number of fixed cameras (camera 1 with lens distortion), [1, 3]",
                   Between(1, 3)});
  visit(Field<double>{"fov_x_deg", &fov_x_deg, "Horizontal field of view, degrees, (10, 120)", Inside(10, 120)});
  visit(Field<double>{"depth_scale_m", &depth_scale_m, "Metres per depth unit in the depth PNGs, (0, 0.01]",
                      AboveUpTo(0, 0.01)});
  visit(Field<int>{"num_track_points", &num_track_points, "Ground-truth track points, [0, 1000000]",
                   Between(0, 1000000)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the point sampling and textures"});
}

class SyntheticScene {
 public:
  explicit SyntheticScene(const SyntheticSceneOptions& options);
  ~SyntheticScene();
  SyntheticScene(const SyntheticScene&) = delete;
  SyntheticScene& operator=(const SyntheticScene&) = delete;

  const Rig& rig() const;
  int num_frames() const;

  // Ray-cast image of camera `camera` at frame `frame` (depth, colour, instance mask).
  RgbdFrame Render(int camera, int frame) const;

  // Distance from a world point to the nearest surface of the scene at `frame`, metres.
  double DistanceToSurface(const Eigen::Vector3d& point_in_world, int frame) const;

  // Samples options.num_track_points surface points at frame 0 and replays them (see the header comment); the
  // tracks carry per-camera visibility and labels (table background, box object, sphere robot).
  void GroundTruth(std::vector<float>* points, std::vector<uint8_t>* visible_per_camera,
                   std::vector<uint8_t>* labels) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes the scene as a P4D episode folder (rig.yaml, <camera>/{rgb,depth,mask}/NNNNNN.png at zlib level
// `png_compression` in [0, 9], timestamps.txt at 30 fps). The tracks file is written by the caller (tracks/ is above
// geometry/).
void WriteSyntheticEpisode(const SyntheticScene& scene, const std::string& folder, Progress* progress,
                           int png_compression = kPngCompressionDefault);

}  // namespace p4d
