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

#include "core/options.h"
#include "core/progress.h"
#include "geometry/image.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_render.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {

struct SimSensorOptions {
  double depth_noise_at_1m_m = 0;  // std. dev. of depth noise at 1 m, scaled by z^2
  // Disparity quantisation (structured light, stereo): depth takes the values 1 / (c k), k integer, so the step at
  // depth z is c z^2 (c in metres at 1 m; a Kinect v1: 2.87 mm, measured 2.98 by `p4d sensor` on a TUM sequence).
  double depth_quantisation_at_1m_m = 0;
  int depth_edge_holes_px = 0;     // depth removed on each side of a depth edge
  double depth_edge_jump_m = 0.03;  // a depth edge: 4-neighbours differing by more than this
  double color_noise = 0;          // std. dev. of additive colour noise, 8-bit units
  double blur_sigma_px = 0;        // Gaussian blur of the colour image
  uint64_t noise_seed = 0;
  bool enabled() const {
    return depth_noise_at_1m_m > 0 || depth_quantisation_at_1m_m > 0 || depth_edge_holes_px > 0 || color_noise > 0 ||
           blur_sigma_px > 0;
  }

  // The fields with their meaning, unit and range (core/options.h): Check() and the CLI flags.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const { CheckFields(*this, "SimSensorOptions"); }
};

template <typename Visit>
void SimSensorOptions::VisitFields(Visit&& visit) {
  visit(Field<double>{"depth_noise_at_1m_m", &depth_noise_at_1m_m,
                      "Depth noise std. dev. at 1 m, metres, grows with depth^2, [0, 0.1] (0 = off)",
                      Between(0, 0.1, "0 = off")});
  visit(Field<double>{"depth_quantisation_at_1m_m", &depth_quantisation_at_1m_m,
                      "Disparity quantisation: the depth step at 1 m, metres, grows with depth^2 (a Kinect v1: "
                      "0.0029), [0, 0.1] (0 = off)", Between(0, 0.1, "0 = off")});
  visit(Field<int>{"depth_edge_holes_px", &depth_edge_holes_px,
                   "Depth removed this many pixels around depth edges, [0, 10] (0 = off)", Between(0, 10, "0 = off")});
  visit(Field<double>{"depth_edge_jump_m", &depth_edge_jump_m, "Depth step that makes an edge, metres, > 0",
                      Above(0)});
  visit(Field<double>{"color_noise", &color_noise, "Colour noise std. dev., 8-bit units, [0, 50] (0 = off)",
                      Between(0, 50, "0 = off")});
  visit(Field<double>{"blur_sigma_px", &blur_sigma_px, "Colour blur sigma, pixels, [0, 5] (0 = off)",
                      Between(0, 5, "0 = off")});
  visit(Field<uint64_t>{"noise_seed", &noise_seed, "Seed of the sensor noise"});
}

// Colour images of rendered episodes: PNG (lossless) or JPEG (at SimEpisodeOptions::jpeg_quality).
enum class SimImageFormat { kPng, kJpg };
// The names are the file extensions.
inline const std::vector<Choice<SimImageFormat>> kSimImageFormatChoices = {{"png", SimImageFormat::kPng},
                                                                           {"jpg", SimImageFormat::kJpg}};

struct SimEpisodeOptions {
  SimRenderOptions render;
  SimFrameOptions frames;
  SimLabelOptions labels;            // which bodies are the robot (mask labels)
  std::vector<std::string> cameras;  // model cameras rendered; empty = all
  SimImageFormat image_format = SimImageFormat::kPng;
  int jpeg_quality = 95;
  SimSensorOptions sensor;
  PngOptions png;  // the zlib level of the PNGs written (colour, depth, masks); not in the resume fingerprint

  // The fields of the nested structs and its own, flat (their names do not collect a prefix): Check() and the CLI
  // flags.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  void Check() const;
};

template <typename Visit>
void SimEpisodeOptions::VisitFields(Visit&& visit) {
  render.VisitFields(visit);
  frames.VisitFields(visit);
  labels.VisitFields(visit);
  visit(Field<std::vector<std::string>>{"cameras", &cameras, "Model cameras to render (default all)"});
  visit(EnumField<SimImageFormat>{"image_format", &image_format, "Colour images: png or jpg", kSimImageFormatChoices});
  visit(Field<int>{"jpeg_quality", &jpeg_quality, "JPEG quality (for jpg), [1, 100]", Between(1, 100)});
  sensor.VisitFields(visit);
  png.VisitFields(visit);
}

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
