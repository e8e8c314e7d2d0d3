// PLY files (binary little-endian) that MeshLab, CloudCompare and Open3D open as they are.
//
//  - Point clouds: vertices with float x y z, uchar red green blue, and, when the cloud has labels, ushort label.
//  - Tracks: one vertex per (frame, track) with x y z, a colour from the frame's time (a turbo colour ramp, blue at
//    the first frame to red at the last), float time (frame index) and int track; plus one edge per consecutive
//    pair of frames of a track (int vertex1, int vertex2), so each track is a polyline.
// Files are written atomically (temporary name, then rename).
#pragma once

#include <string>

#include "core/options.h"
#include "geometry/point_cloud.h"
#include "tracks/tracks.h"

namespace p4d {

void WritePointCloudPly(const PointCloud& cloud, const std::string& path);

// Reads a binary little-endian or ASCII PLY with float or double x y z, optional uchar red green blue and an
// optional integer label. Throws InputError naming the file and the header line or element it could not read.
PointCloud ReadPointCloudPly(const std::string& path);

struct TracksPlyOptions {
  int frame_stride = 1;
  bool visible_only = false;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"frame_stride", &frame_stride, "Write every k-th frame only, >= 1", AtLeast(1)});
    visit(Field<bool>{"visible_only", &visible_only,
                      "Drop the vertices of frames where a track is not visible, and break its polyline there"});
  }
  void Check() const { CheckFields(*this, "TracksPlyOptions"); }
};

struct TracksPlySummary {
  int64_t vertices = 0;
  int64_t edges = 0;
};

TracksPlySummary WriteTracksPly(const Tracks& tracks, const std::string& path, const TracksPlyOptions& options);

}  // namespace p4d
