// Overlay videos and stills of tracks drawn over an episode's colour frames (`p4d viz`, `p4d annotate`).
//
// Per camera: an MJPEG AVI (<out>/<camera>.avi, one video frame per episode frame) and PNG stills at chosen frames
// (<out>/<camera>_<frame number>.png). Each track is drawn where its world position projects into the camera
// (through the rig's intrinsics and world_from_camera at that frame): a trail over the last `trail_frames` frames
// coloured by time (OpenCV's plasma map over the trail: purple = older, yellow = now), a filled dot where the point
// is visible at the frame, and a small hollow grey square where it is hidden (its estimated position). Visibility
// is the tracks file's per-camera visibility for that camera when it has it, otherwise the overall visibility.
// Points behind the camera or outside the image are not drawn.
//
// Each file is written under a temporary name and renamed when complete; files already there are kept (a run
// started again completes the missing ones).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/progress.h"
#include "geometry/episode.h"
#include "tracks/tracks.h"

namespace p4d {

struct OverlayOptions {
  int trail_frames = 10;        // frames of trail behind each point, [0, 1000]
  int max_points = 400;         // tracks drawn (evenly spaced over the track indices), [1, 100000]
  double fps = 10;              // video frame rate, (0, 240]
  int num_stills = 3;           // PNG stills per camera at evenly spaced frames (first and last included), [0, 100]
  std::vector<std::string> cameras;  // cameras drawn; empty = all
  void Check() const;
};

struct OverlaySummary {
  std::vector<std::string> files;  // written or already there
  int files_written = 0;           // this run
  // Per camera drawn this run: mean over frames of the share of drawn points inside the image that are visible,
  // and of the share of drawn points inside the image.
  std::vector<std::string> cameras;
  std::vector<double> visible_drawn_fraction;
  std::vector<double> inside_fraction;
};

// Throws InputError when the tracks' frame count differs from the episode's or a camera is not in the rig.
OverlaySummary RunOverlay(const Episode& episode, const Tracks& tracks, const OverlayOptions& options,
                          const std::string& out_folder, Progress* progress);

}  // namespace p4d
