// Rendered RGB-D episodes from a MuJoCo model and a state sequence (`p4d simulate render`).
//
// Writes a P4D episode folder (docs/formats.md): rig.yaml with the exact intrinsics (from each camera's fovy) and
// world_from_camera (static, or a per-frame pose file for cameras on moving bodies); per camera rgb/ (PNG or
// JPEG), depth/ (16-bit PNG at `render.depth_scale_m`, 0 = nothing drawn or beyond 16 bits) and mask/ (instance
// masks: 0 = static background or nothing, otherwise 1 + the MuJoCo body id of the movable body drawn there);
// masks.yaml naming each mask value's body and label; timestamps.txt with the states' times.
//
// Optional sensor realism, off by default and seeded: depth noise whose standard deviation grows with the square
// of the depth, holes along depth edges, colour noise and blur — so the tracker can be scored on clean and on
// sensor-like input.
//
// Resuming: frames are written atomically and an interrupted run started again skips the frames already there.
// The folder remembers what it was rendered from (.p4d_render); rendering other states or options into it is an
// InputError rather than a mixed episode. rig.yaml is written last: a folder with rig.yaml is complete.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/progress.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_render.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {

struct SimSensorOptions {
  double depth_noise_at_1m_m = 0;  // std. dev. of depth noise at 1 m, metres, scaled by z^2; [0, 0.1], 0 = off
  int depth_edge_holes_px = 0;     // pixels of depth removed on each side of a depth edge, [0, 10], 0 = off
  double depth_edge_jump_m = 0.03;  // a depth edge: 4-neighbours differing by more than this, metres, > 0
  double color_noise = 0;          // std. dev. of additive colour noise, 8-bit units, [0, 50], 0 = off
  double blur_sigma_px = 0;        // Gaussian blur of the colour image, pixels, [0, 5], 0 = off
  uint64_t seed = 0;               // seed of the noise
  bool enabled() const {
    return depth_noise_at_1m_m > 0 || depth_edge_holes_px > 0 || color_noise > 0 || blur_sigma_px > 0;
  }
  void Check() const;
};

struct SimEpisodeOptions {
  SimRenderOptions render;
  SimFrameOptions frames;
  SimLabelOptions labels;            // which bodies are the robot (mask labels)
  std::vector<std::string> cameras;  // model cameras rendered; empty = all
  std::string image_format = "png";  // colour images: "png" or "jpg"
  int jpeg_quality = 95;             // for "jpg", [1, 100]
  SimSensorOptions sensor;
  void Check() const;
};

struct SimEpisodeSummary {
  int num_frames = 0;
  int frames_rendered = 0;  // frames with at least one view rendered this run (the rest were already there)
  std::vector<std::string> cameras;
  std::vector<bool> camera_moving;
  std::vector<double> depth_valid_fraction;  // per camera, over the views rendered this run
  double ms_per_render = 0;                  // per camera and frame (colour, depth, segmentation), this run
};

SimEpisodeSummary RunSimulateRender(SimModel* model, const SimStateSequence& states, const std::string& folder,
                                    const SimEpisodeOptions& options, Progress* progress);

// Applies the sensor model to one rendered view (in place). `frame` and `camera` pick the noise stream, so
// each image's noise is a function of the seed alone, whatever order images are rendered in.
void ApplySensorModel(const SimSensorOptions& options, int frame, int camera, SimImages* images);

}  // namespace p4d
