// PLY files (binary little-endian) that MeshLab, CloudCompare and Open3D open as they are.
//
//  - Point clouds: vertices with float x y z, uchar red green blue, and, when the cloud has labels, ushort label.
//  - Tracks: one vertex per (frame, track) with x y z, a colour from the frame's time (a turbo colour ramp, blue at
//    the first frame to red at the last), float time (frame index) and int track; plus one edge per consecutive
//    pair of frames of a track (int vertex1, int vertex2), so each track is a polyline.
// Files are written atomically (temporary name, then rename).
#pragma once

#include <string>

#include "geometry/point_cloud.h"
#include "tracks/tracks.h"

namespace p4d {

void WritePointCloudPly(const PointCloud& cloud, const std::string& path);

// Reads a binary little-endian or ASCII PLY with float or double x y z, optional uchar red green blue and an
// optional integer label. Throws InputError naming the file and the header line or element it could not read.
PointCloud ReadPointCloudPly(const std::string& path);

struct TracksPlyOptions {
  // Write every k-th frame only. >= 1.
  int frame_stride = 1;
  // Drop the vertices of frames where a track is not visible, and break its polyline there.
  bool visible_only = false;

  void Check() const;
};

struct TracksPlySummary {
  int64_t vertices = 0;
  int64_t edges = 0;
};

TracksPlySummary WriteTracksPly(const Tracks& tracks, const std::string& path, const TracksPlyOptions& options);

}  // namespace p4d
