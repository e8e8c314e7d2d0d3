// Reading and writing tracks files (HDF5, docs/formats.md). The file is plain HDF5, readable with h5py:
//   /points              float32 [T, N, 3]   world metres
//   /visible             uint8   [T, N]
//   /query_frame         int32   [N]
//   /label               uint8   [N]        PointLabel codes
//   /visible_per_camera  uint8   [C, T, N]  optional, attribute camera_names on it
//   /frame_numbers       int64   [T]        optional
//   /timestamps_s        float64 [T]        optional
// and root attributes format_version (int), tool_version, command_line, options_json, rig_yaml, episode (strings).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tracks/tracks.h"

namespace p4d {

// Checks `tracks` (Tracks::Check) and writes it atomically: to a temporary file renamed when complete.
void WriteTracks(const Tracks& tracks, const std::string& path);

// Reads and checks a tracks file. Throws InputError naming the file and dataset for a missing file, a file that is
// not HDF5, a missing dataset, a wrong element type or shape, an unsupported format_version, or bad values.
Tracks ReadTracks(const std::string& path);

// Gathers tracks files into one, atomically: file `groups[i].second` becomes group `groups[i].first` (e.g.
// "data/demo_0", the key robomimic trainers use) with its datasets and attributes copied as they are. The sources
// are read, not checked beyond being HDF5 files.
void GatherTracksFiles(const std::vector<std::pair<std::string, std::string>>& groups, const std::string& path);

}  // namespace p4d
