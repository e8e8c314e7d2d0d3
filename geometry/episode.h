// An episode: the recorded RGB-D frames of one demonstration, with its rig.
//
// Two layouts are read (docs/formats.md):
//  - the P4D layout, a folder with `rig.yaml` and per camera `<name>/rgb/<frame>.png|jpg`,
//    `<name>/depth/<frame>.png` (16-bit, 0 = no depth) and optionally `<name>/mask/<frame>.png`; optional
//    `timestamps.txt` ("frame seconds" per line);
//  - the TUM RGB-D layout (`rgb.txt`, `depth.txt`, `groundtruth.txt`), read as a one-camera episode named "rgb"
//    with moving poses, depth factor 5000 and nearest-timestamp association.
//
// OpenEpisode only lists and checks the files; images are decoded on demand by LoadFrame so that memory does not
// grow with episode length.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d {

struct EpisodeOptions {
  // TUM layout: largest time difference for associating an RGB frame with a depth frame and a ground-truth pose
  // (the value of TUM's associate.py).
  double tum_max_time_difference_s = 0.02;
  // TUM layout: the camera pose at an image's time is interpolated (linear, slerp) between the ground-truth poses
  // around it when they are at most this far apart; otherwise the nearest pose within tum_max_time_difference_s.
  double tum_max_pose_gap_s = 0.1;
  // TUM layout: fewest frames left after dropping entries with missing files or no depth or pose.
  int tum_min_frames = 1;

  // The fields with their meaning, unit and range (core/options.h): Check() and the CLI flags.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"tum_max_time_difference_s", &tum_max_time_difference_s,
                        "TUM layout: largest RGB/depth/pose time difference for association, seconds, (0, 1]",
                        AboveUpTo(0, 1)});
    visit(Field<double>{"tum_max_pose_gap_s", &tum_max_pose_gap_s,
                        "TUM layout: poses are interpolated between ground-truth poses at most this far apart, "
                        "seconds, >= 0 (0 = nearest pose only)",
                        AtLeast(0, "0 = nearest pose only")});
    visit(Field<int>{"tum_min_frames", &tum_min_frames,
                     "TUM layout: fewest frames left after dropping entries with missing files, no depth or no pose, "
                     ">= 1",
                     AtLeast(1)});
  }
  // Throws InputError "EpisodeOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

struct FrameFiles {
  std::string rgb;    // path of the colour image
  std::string depth;  // path of the 16-bit depth image
  std::string mask;   // path of the mask image, empty when the camera has none for this frame
};

struct Episode {
  std::string path;    // the folder that was opened
  std::string layout;  // "p4d" or "tum"
  Rig rig;
  // Frame numbers shared by all cameras, ascending. Frame index i (0-based) refers to frames[i].
  std::vector<int64_t> frames;
  // Seconds per frame index; empty when the episode has no timestamps.
  std::vector<double> timestamps_s;
  // files[camera][frame index], cameras in rig order.
  std::vector<std::vector<FrameFiles>> files;
  // The file naming the mask values (masks.yaml, docs/formats.md): <path>/masks.yaml when it exists, else empty.
  // `p4d annotate` points it at the masks it computed.
  std::string masks_yaml;
  // TUM layout: RGB frames without a depth frame or pose within the time tolerance (dropped, counted here).
  int64_t unassociated_frames = 0;
  // TUM layout: list entries whose image file is absent (an excerpt, a partial download: dropped, counted here).
  int64_t missing_files = 0;
  // Where the intrinsics came from: "rig.yaml", "intrinsics.yaml", "TUM freiburgN (published calibration)" or
  // "ROS defaults (sequence not identified)".
  std::string intrinsics_source;

  int num_cameras() const { return static_cast<int>(rig.cameras.size()); }
  int num_frames() const { return static_cast<int>(frames.size()); }
  bool has_masks(int camera) const;
};

// Opens and checks an episode. Throws InputError for: a missing rig file, an empty episode, a camera folder or
// image folder missing, image files whose names are not frame numbers, frames present in one camera (or in rgb/)
// but missing in another (or in depth/), a moving camera without a pose for a frame, malformed TUM lists.
Episode OpenEpisode(const std::string& path, const EpisodeOptions& options = {});

struct RgbdFrame {
  DepthImage depth;
  ColorImage color;
  LabelImage mask;  // empty (0 x 0) when the camera has no mask for this frame
};

// Decodes one camera's frame and checks it: depth, colour and mask must have the rig camera's size. Throws
// InputError naming the image file otherwise.
RgbdFrame LoadFrame(const Episode& episode, int camera, int frame_index);

}  // namespace p4d
