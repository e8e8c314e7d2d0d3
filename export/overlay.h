// Overlay videos and stills of tracks drawn over an episode's colour frames (`p4d viz`, `p4d annotate`).
//
// Per camera: an H.264 MP4 (<out>/<camera>.mp4, one video frame per episode frame; MJPEG <camera>.avi when this
// OpenCV cannot write H.264, or when asked: the summary names the codec and why) and PNG stills at chosen frames
// (<out>/<camera>_<frame number>.png), both at the camera's resolution times `scale` (small cameras doubled), with a
// legend; optionally all cameras side by side in one more video (<out>/all.mp4). Each track is drawn where its world position projects into the camera
// (through the rig's intrinsics and world_from_camera at that frame): a trail over the last `trail_frames` frames
// coloured by time (OpenCV's plasma map over the trail: purple = older, yellow = now), a filled dot where the point
// is visible at the frame, and a small hollow grey square where it is hidden (its estimated position). Visibility
// is the tracks file's per-camera visibility for that camera when it has it, otherwise the overall visibility.
// Points behind the camera or outside the image are not drawn.
//
// Each file is written under a temporary name and renamed when complete; files already there are kept (a run
// killed and started again completes the missing ones). A video is read back before it is renamed: one cut short
// (a full disk) is an InputError. A run that fails leaves the folder as it found it (core/atomic_file.h OutputRun).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "tracks/tracks.h"

namespace p4d {

enum class VideoCodec {
  kH264,   // MP4 (fourcc avc1: OpenCV's FFmpeg backend with libx264), MJPEG when that cannot be opened
  kMjpeg,  // AVI
};

// x264's presets, fastest first (the names are x264's).
enum class VideoPreset { kUltrafast, kSuperfast, kVeryfast, kFaster, kFast, kMedium, kSlow, kSlower, kVeryslow };

inline const std::vector<Choice<VideoPreset>> kVideoPresetChoices = {
    {"ultrafast", VideoPreset::kUltrafast}, {"superfast", VideoPreset::kSuperfast},
    {"veryfast", VideoPreset::kVeryfast},   {"faster", VideoPreset::kFaster},
    {"fast", VideoPreset::kFast},           {"medium", VideoPreset::kMedium},
    {"slow", VideoPreset::kSlow},           {"slower", VideoPreset::kSlower},
    {"veryslow", VideoPreset::kVeryslow}};

struct OverlayOptions {
  int trail_frames = 10;
  int max_drawn_points = 400;
  double fps = 10;
  int num_stills = 3;
  std::vector<std::string> cameras;  // empty = all
  VideoCodec codec = VideoCodec::kH264;
  // x264's preset for H.264 videos: faster ones write larger files. Measured on the board sample's overlays
  // (docs/benchmarks.md): medium (x264's default, what OpenCV's writer used) against veryfast.
  VideoPreset video_preset = VideoPreset::kVeryfast;
  int scale = 0;             // image scale factor, 0 = auto (2 for cameras narrower than kAutoScaleBelowPx, else 1)
  bool side_by_side = false;  // also one video of all drawn cameras side by side
  bool legend = true;         // draw the legend (visible, hidden, trail time scale)

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON summary.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"trail_frames", &trail_frames, "Frames of trail behind each point, [0, 1000]", Between(0, 1000)});
    visit(Field<int>{"max_drawn_points", &max_drawn_points,
                     "Tracks drawn (evenly spaced over the track indices), [1, 100000]", Between(1, 100000)});
    visit(Field<double>{"fps", &fps, "Video frame rate, (0, 240]", AboveUpTo(0, 240)});
    visit(Field<int>{"num_stills", &num_stills,
                     "PNG stills per camera at evenly spaced frames (first and last included), [0, 100]",
                     Between(0, 100)});
    visit(Field<std::vector<std::string>>{"cameras", &cameras, "Cameras drawn (default all)"});
    visit(EnumField<VideoCodec>{"codec", &codec, "Video codec: h264 (MP4; MJPEG when unavailable) or mjpeg (AVI)",
                                {{"h264", VideoCodec::kH264}, {"mjpeg", VideoCodec::kMjpeg}}});
    visit(EnumField<VideoPreset>{"video_preset", &video_preset,
                                 "x264 preset of H.264 videos (faster: larger files): ultrafast ... veryslow",
                                 kVideoPresetChoices});
    visit(Field<int>{"scale", &scale, "Image scale of videos and stills, [0, 4] (0 = 2 for cameras under 640 px wide)",
                     Between(0, 4)});
    visit(Field<bool>{"side_by_side", &side_by_side, "Also one video of all drawn cameras side by side (all.mp4)"});
    visit(Field<bool>{"legend", &legend, "Draw the legend: visible, hidden, trail time scale"});
  }
  void Check() const { CheckFields(*this, "OverlayOptions"); }
};

struct OverlaySummary {
  std::vector<std::string> files;  // written or already there
  int files_written = 0;           // this run
  // Per camera drawn this run: mean over frames of the share of drawn points inside the image that are visible,
  // and of the share of drawn points inside the image.
  std::vector<std::string> cameras;
  std::vector<double> visible_drawn_fraction;
  std::vector<double> inside_fraction;
  std::string codec;     // "h264" or "mjpeg"
  std::string fallback;  // why MJPEG was used although H.264 was asked for; empty otherwise
};

// Cameras narrower than this are drawn at twice their size when OverlayOptions::scale is 0.
constexpr int kAutoScaleBelowPx = 640;

// The tracks an overlay draws — at most options.max_drawn_points, evenly spaced over the track indices, in order —
// as tracks of their own: RunOverlay draws the same images from them as from all the tracks, so a caller may free
// the others first (a long episode's tracks are most of a worker's memory growth).
Tracks DrawnTracks(const Tracks& tracks, const OverlayOptions& options);

// Throws InputError when the tracks' frame count differs from the episode's or a camera is not in the rig.
OverlaySummary RunOverlay(const Episode& episode, const Tracks& tracks, const OverlayOptions& options,
                          const std::string& out_folder, Progress* progress);

}  // namespace p4d
