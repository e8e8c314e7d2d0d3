// TAPVid-3D `.npz` files: tracks exchanged with other 3D trackers' tools (SpatialTrackerV2, TAPIP3D, the TAPVid-3D
// evaluation code).
//
// An npz is a zip archive of .npy arrays. Written (uncompressed entries, as numpy.savez):
//   tracks_XYZ      float64 [T, N, 3]  positions in the camera's frame (OpenCV axes), metres
//   visibility      bool    [T, N]     visible in that camera (per-camera visibility when the tracks have it)
//   queries_xyt     float32 [N, 3]     pixel x, y of each track at its query frame, and that frame index t
//   fx_fy_cx_cy     float64 [4]        the camera's intrinsics (pixels)
//   extrinsics_w2c  float64 [T, 4, 4]  camera_from_world per frame
// Read: the same keys, stored or deflated (numpy.savez_compressed), tracks_XYZ float32 or float64, visibility bool
// or uint8; extrinsics_w2c optional (the rig's camera poses are used without it).
#pragma once

#include <string>
#include <vector>

#include "geometry/rig.h"
#include "tracks/tracks.h"

namespace p4d {

// Writes `tracks` as seen by `camera` at episode frames `frame_numbers` ([T]); atomically.
void WriteTapvidNpz(const Tracks& tracks, const RigCamera& camera, const std::vector<int64_t>& frame_numbers,
                    const std::string& path);

// Reads an npz into world tracks (query_frame from queries_xyt's t, labels unknown, no per-camera visibility) at
// episode frames `frame_numbers` ([T]; empty: 0 .. T-1).
// Throws InputError naming the file and array for a missing array, another dtype, Fortran order, or shapes that
// do not agree.
Tracks ReadTapvidNpz(const std::string& path, const RigCamera& camera, const std::vector<int64_t>& frame_numbers);

}  // namespace p4d
