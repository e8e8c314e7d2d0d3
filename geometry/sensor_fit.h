// What a depth sensor does, measured from a recording (`p4d sensor`): the depth noise of still surfaces
// (sigma(z)^2 = floor^2 + (k z^2)^2, geometry/depth_noise.h; frame pairs spread over the episode, a moving camera's
// pixels moved with its poses), the depth quantisation (structured light and stereo sensors quantise disparity, so
// the step between the depth values they can report grows as z^2: step = c z^2), and where the depth has holes — at
// depth edges (shadows, mixed pixels), on dark surfaces (too little returned light), elsewhere (range, grazing
// angles, specular surfaces). These are the parameters a sensor-like render should match.
#pragma once

#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/depth_noise.h"
#include "geometry/episode.h"

namespace p4d {

struct SensorFitOptions {
  int frame_pairs = 8;        // (frame, next frame) pairs spread over the episode for the noise
  int hole_frames = 16;       // frames spread over the episode for holes and quantisation
  int edge_px = 2;            // a hole within this many pixels of a depth edge is an edge hole
  double edge_jump_rel = 0.03;  // a depth edge: neighbours differ by more than this x depth
  int dark_grey = 40;         // a pixel darker than this (8-bit grey) is dark
  double bin_m = 0.5;         // depth bins of the quantisation table, metres

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"frame_pairs", &frame_pairs, "Frame pairs spread over the episode for the noise, [1, 1000]",
                     Between(1, 1000)});
    visit(Field<int>{"hole_frames", &hole_frames, "Frames spread over the episode for holes and quantisation, "
                                                  "[1, 10000]", Between(1, 10000)});
    visit(Field<int>{"edge_px", &edge_px, "Holes within this of a depth edge are edge holes, pixels, [0, 20]",
                     Between(0, 20)});
    visit(Field<double>{"edge_jump_rel", &edge_jump_rel, "A depth edge: neighbours differ by more than this x depth, "
                                                         "> 0", Above(0)});
    visit(Field<int>{"dark_grey", &dark_grey, "Pixels darker than this (8-bit grey) are dark, [0, 255]",
                     Between(0, 255)});
    visit(Field<double>{"bin_m", &bin_m, "Depth bins of the quantisation table, metres, > 0", Above(0)});
  }
  void Check() const { CheckFields(*this, "SensorFitOptions"); }
};

struct QuantisationBin {
  double depth_m = 0;  // the bin's median depth
  double step_m = 0;   // the median step between adjacent depth values the sensor reported there
};

struct SensorModel {
  std::vector<std::string> cameras;
  std::vector<DepthNoise> noise;  // per camera
  // Per camera: c of step = c z^2 (metres at 1 m), fitted to the bins whose steps exceed the file's unit twice (0:
  // no quantisation above the file's unit), and the table it was fitted to.
  std::vector<double> quantisation_at_1m_m;
  std::vector<std::vector<QuantisationBin>> quantisation;
  // Per camera, shares of the image's pixels without depth: all, at depth edges, on dark pixels (off edges), the rest.
  std::vector<double> holes, edge_holes, dark_holes, other_holes;
  // Per camera, the share of its pixels that are at edges and that are dark (what the hole shares are out of).
  std::vector<double> edge_pixels, dark_pixels;
};

// c of the quantisation step c z^2 (metres at 1 m) of the values these depth images hold (scale_m metres per unit),
// fitted per bin_m depth bin as RunSensorFit does, and the table it was fitted to (may be null); 0 when the values
// show no regular steps above the file's unit.
double FitDepthQuantisation(const std::vector<const DepthImage*>& depths, double scale_m, double bin_m,
                            std::vector<QuantisationBin>* table);

// Throws InputError for bad options or an episode of one frame.
SensorModel RunSensorFit(const Episode& episode, const SensorFitOptions& options, Progress* progress);

}  // namespace p4d
