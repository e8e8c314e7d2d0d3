// A demo of a robomimic HDF5 file read as an episode, images and depth straight from the file (no PNG conversion):
// the layout is described in geometry/episode.h and docs/formats.md. Its own library (p4d_robomimic, HDF5) so that
// geometry links no HDF5: a program that reads such episodes registers RobomimicEpisodeFormat() once.
#pragma once

#include <string>

#include "geometry/episode.h"

namespace p4d {

// The format "robomimic" of RegisterEpisodeFormat: it claims "FILE.hdf5#demo_N" (or .h5) and a bare FILE.hdf5, and
// throws InputError for a bare file ("a demo of the file"), a missing file or a demo name not demo_N.
EpisodeFormat RobomimicEpisodeFormat();

// Opens demo `demo` ("demo_N") of `file`. Throws InputError naming the file and the dataset or attribute for a
// missing demo, no camera_info, a camera without its image or depth dataset, mismatched shapes, or a z-buffer depth
// without its near and far planes.
Episode OpenRobomimicEpisode(const std::string& file, const std::string& demo, const EpisodeOptions& options);

}  // namespace p4d
