// Calibration videos of several cameras recorded together: the frame times of each video from a timestamps file,
// and frames of different cameras paired by time into shared frame numbers (`p4d calibrate --camera NAME=FILE.mp4
// --timestamps FILE.csv`).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/options.h"

namespace p4d {

struct VideoSyncOptions {
  double sync_tolerance_s = 0.02;  // frames of different cameras at most this far apart in time are one view
  int frame_step = 1;              // every frame_step-th time-paired view is used

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON report.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"sync_tolerance_s", &sync_tolerance_s,
                        "Video frames of different cameras at most this far apart in time are paired, seconds, "
                        "(0, 1]",
                        AboveUpTo(0, 1)});
    visit(Field<int>{"frame_step", &frame_step,
                     "Videos: use every N-th frame (of the time-paired frames), >= 1 (bounds the run)", AtLeast(1)});
  }
  // Throws InputError "VideoSyncOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

// caliscope's timestamps file: a header `sync_index,cam_id,frame_time`, then one row per recorded frame (frame_time
// in seconds on one clock shared by the cameras). Returns per cam_id the times of its frames in recording order
// (ascending frame_time: frame i of the camera's video is the i-th). InputError naming the file and line for a
// wrong header, a malformed row, a negative cam_id, a time that is not finite, or no rows.
std::map<int, std::vector<double>> ReadCaliscopeTimestamps(const std::string& path);

// One camera's plain timestamps file: a header `frame,time_s`, then one row per frame of its video, in order
// (frame 0, 1, 2, ...; time_s in seconds on a clock shared with the other cameras' files). Returns the times by
// frame. InputError naming the file and line for a wrong header, a malformed row, a frame out of order, a time that
// is not finite, or no rows.
std::vector<double> ReadFrameTimes(const std::string& path);

// Pairs the frames of several cameras by time: frame_times[c][i] is the time of camera c's frame i (ascending).
// Returns per camera per frame its frame number: frames of different cameras within tolerance_s of the first
// frame of their group share one number (a camera contributes at most one frame per group, the first); numbers
// count the groups in time order. Then every frame_step-th group is kept, the others' frames get -1. Throws
// InputError when the times of a camera are not ascending.
std::vector<std::vector<int64_t>> PairFramesByTime(const std::vector<std::vector<double>>& frame_times,
                                                   const VideoSyncOptions& options);

// The cam_id of a camera in a caliscope timestamps file: the trailing digits of its video's file stem (cam_0.mp4
// -> 0), else of its name; -1 when neither ends in digits.
int CaliscopeCameraId(const std::string& name, const std::string& video);

}  // namespace p4d
