// Writes the first camera's first N frames of an episode as a raw realsense-ros recording (rgb8 + 32FC1 metres,
// both camera_infos): a ROS 1 bag (WriteRawRgbdBag) or a ROS 2 MCAP file (WriteRawRgbdMcap), for the tests of
// ROS 2 recordings on real frames (tests/rosbag2_test.sh, ../shared/data/tum_fr3_teddy_part).
// Usage: make_raw_recording EPISODE FRAMES OUT.bag|OUT.mcap [zstd|lz4]
#include <cstdio>
#include <string>

#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rosbag/rosbag_import.h"

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5) {
    std::fprintf(stderr, "usage: make_raw_recording EPISODE FRAMES OUT.bag|OUT.mcap [zstd|lz4]\n");
    return 2;
  }
  try {
    const p4d::Episode episode = p4d::OpenEpisode(argv[1]);
    const int frames = std::stoi(argv[2]);
    const std::string out = argv[3];
    if (out.size() > 4 && out.compare(out.size() - 4, 4, ".bag") == 0) {
      p4d::WriteRawRgbdBag(episode, 0, frames, out);
    } else {
      p4d::WriteRawRgbdMcap(episode, 0, frames, out, argc == 5 ? argv[4] : "");
    }
  } catch (const p4d::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
