// A demo of a robomimic HDF5 file read as an episode, images and depth straight from the file (no PNG conversion).
// Internal to geometry/episode.cc; the layout is described in geometry/episode.h and docs/formats.md.
#pragma once

#include <string>

#include "geometry/episode.h"

namespace p4d {

// Opens demo `demo` ("demo_N") of `file`. Throws InputError naming the file and the dataset or attribute for a
// missing demo, no camera_info, a camera without its image or depth dataset, mismatched shapes, or a z-buffer depth
// without its near and far planes.
Episode OpenRobomimicEpisode(const std::string& file, const std::string& demo, const EpisodeOptions& options);

// Reads frame `frame_index` of camera `camera` (flipped top-down and converted to metric depth as the episode says):
// its colour when `color`, its depth when `depth` (the other left empty).
RgbdFrame LoadRobomimicFrame(const Episode& episode, int camera, int frame_index, bool color, bool depth);

}  // namespace p4d
