// The offline 4D viewer page (`p4d view`, `p4d annotate`): one self-contained HTML file — the viewer script (three.js
// bundled by esbuild, viewer/) inlined, the data embedded — that opens by double-click, no server, no network.
//
// Embedded: per frame the fused point cloud of every camera (depth pixels lifted through the rig, `cloud_points`
// per frame in all, every k-th valid pixel in raster order, with their colours); one or two sets of tracks (e.g.
// predicted and ground truth; error lines between them when they have the same points) with visibility and
// labels, at most `max_points` each (evenly spaced over the track indices); the cameras' intrinsics and
// world_from_camera per frame (moving cameras move). Positions are int16 with an origin and a scale per array
// (well under 0.1 mm for a 2 m scene), the arrays base64 in the page; the summary reports the bytes per part.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "geometry/episode.h"
#include "tracks/tracks.h"

namespace p4d {

struct ViewOptions {
  int cloud_points = 6000;  // fused cloud points per frame, all cameras together, [0, 1000000] (0 = no cloud)
  // The whole page's cloud at most this many points (9 bytes each, 12 in the page): a long episode gets fewer points
  // per frame than cloud_points, and the page says so. 1.5 M: a 13.5 MB cloud, 250 frames at the default.
  int64_t max_cloud_points = 1500000;
  int max_points = 1000;    // tracks drawn per set, [1, 1000000]
  double fps = 10;          // playback frame rate at speed 1, (0, 240]
  std::string title;        // page title, empty = the episode's path

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"cloud_points", &cloud_points,
                     "Fused cloud points per frame, all cameras together, [0, 1000000] (0 = no cloud)",
                     Between(0, 1000000)});
    visit(Field<int64_t>{"max_cloud_points", &max_cloud_points,
                         "The page's cloud over all frames at most this many points (a long episode's frames get "
                         "fewer, the page says so), [1, 100000000]",
                         Between(1, 100000000)});
    visit(Field<int>{"max_points", &max_points, "Tracks drawn per set (evenly spaced), [1, 1000000]",
                     Between(1, 1000000)});
    visit(Field<double>{"fps", &fps, "Playback frame rate at speed 1, (0, 240]", AboveUpTo(0, 240)});
    visit(Field<std::string>{"title", &title, "Page title (default: the episode's path)"});
  }
  void Check() const { CheckFields(*this, "ViewOptions"); }
};

struct NamedTracks {
  std::string name;  // shown in the legend, e.g. "tracks", "ground truth"
  const Tracks* tracks = nullptr;
};

struct ViewSummary {
  int64_t bytes = 0;                         // the page
  std::map<std::string, int64_t> part_bytes;  // viewer script, cloud, tracks, cameras (before base64)
  int frames = 0;
  int cameras = 0;
  int64_t cloud_points = 0;  // all frames
  int cloud_points_per_frame = 0;  // the budget per frame used (cloud_points, or fewer for a long episode)
  std::vector<int> tracks_drawn;
};

// Writes the page to `html_path` atomically. `viewer_script` is the bundled viewer (viewer/dist: CMake builds it as
// build/viewer/viewer.js). Throws InputError when a tracks set's frame count differs from the episode's.
ViewSummary RunView(const Episode& episode, const std::vector<NamedTracks>& tracks, const ViewOptions& options,
                    const std::string& viewer_script, const std::string& html_path, Progress* progress);

}  // namespace p4d
