// p4d info EPISODE: what an episode holds, and whether it is readable. A ROS bag (ROS 1 or 2) that is no episode:
// what it holds (like `ros2 bag info`) and why it is no episode (exit 2).
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/rosbag/rosbag_import.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct InfoArgs {
  std::string episode;
  int depth_frames = 0;  // frames sampled for depth statistics, evenly spread; 0 = all
  std::string json;      // also write the information as JSON here
  EpisodeOptions episode_options;
};

struct DepthStats {
  int frames = 0;
  int64_t pixels = 0;
  int64_t valid = 0;
  std::array<int64_t, 65536> histogram{};
  // Depth in units at quantile q of the valid pixels.
  int Quantile(double q) const {
    const int64_t target = static_cast<int64_t>(std::floor(q * std::max<int64_t>(valid - 1, 0)));
    int64_t seen = 0;
    for (int d = 1; d < 65536; ++d) {
      seen += histogram[d];
      if (seen > target) return d;
    }
    return 0;
  }
};

// The episode; for a ROS bag that is none (no colour-depth pair, a missing camera_info), what the bag holds is
// printed before the reason is thrown (exit 2).
Episode OpenBagOrEpisode(const InfoArgs& args) {
  const bool bag = fs::path(args.episode).extension() == ".bag" || IsRos2Recording(args.episode);
  try {
    return OpenEpisode(args.episode, args.episode_options);
  } catch (const InputError& e) {
    if (!bag) throw;
    std::string contents;
    try {
      contents = DescribeRecording({args.episode});
    } catch (const InputError&) {
      throw e;  // the recording itself cannot be read: the episode's reason says why
    }
    fmt::print("{}not an episode: {}\n", contents, e.what());
    throw;
  }
}

void RunInfo(const InfoArgs& args) {
  if (args.depth_frames < 0) {
    throw InputError("info", "--depth-frames", "a number of frames >= 0 (0 = all)", std::to_string(args.depth_frames));
  }
  const Episode episode = OpenBagOrEpisode(args);
  std::vector<int> sampled;
  const int n = episode.num_frames();
  const int count = args.depth_frames <= 0 ? n : std::min(args.depth_frames, n);
  for (int i = 0; i < count; ++i) sampled.push_back(count == 1 ? 0 : static_cast<int>(std::lround(i * (n - 1.0) / (count - 1))));

  ProgressBar progress;
  progress.Start("depth statistics", static_cast<int64_t>(sampled.size()) * episode.num_cameras());
  std::vector<DepthStats> stats(episode.num_cameras());
  for (int c = 0; c < episode.num_cameras(); ++c) {
    for (int frame_index : sampled) {
      const RgbdFrame frame = LoadFrame(episode, c, frame_index);
      ++stats[c].frames;
      stats[c].pixels += static_cast<int64_t>(frame.depth.data.size());
      for (uint16_t d : frame.depth.data) {
        if (d != 0) {
          ++stats[c].valid;
          ++stats[c].histogram[d];
        }
      }
      progress.Advance(1);
    }
  }
  progress.Finish();

  nlohmann::json info;
  info["episode"] = episode.path;
  info["layout"] = LayoutName(episode.layout);
  info["frames"] = n;
  info["first_frame_number"] = episode.frames.front();
  info["last_frame_number"] = episode.frames.back();
  info["intrinsics_source"] = episode.intrinsics_source;
  if (episode.layout == EpisodeLayout::kTum) {
    info["unassociated_frames"] = episode.unassociated_frames;
    info["missing_files"] = episode.missing_files;
  }
  std::string text = fmt::format("episode  {} ({} layout)\nframes   {} (frame numbers {}..{})", episode.path,
                                 LayoutName(episode.layout), n, episode.frames.front(), episode.frames.back());
  if (!episode.timestamps_s.empty()) {
    const double duration = episode.timestamps_s.back() - episode.timestamps_s.front();
    text += fmt::format(", {:.3f} s, {:.1f} fps", duration, duration > 0 ? (n - 1) / duration : 0.0);
    info["duration_s"] = duration;
  }
  if (episode.layout == EpisodeLayout::kTum) {
    text += fmt::format(", {} RGB frames without depth or pose and {} with missing files dropped",
                        episode.unassociated_frames, episode.missing_files);
  }
  text += fmt::format("\nintrinsics from {}", episode.intrinsics_source);
  if (episode.layout == EpisodeLayout::kRobomimic) {
    info["depth_source"] = episode.depth_source;
    info["skipped_cameras"] = episode.skipped_cameras;
    text += fmt::format("\ndepth    {}", episode.depth_source);
    for (const std::string& name : episode.skipped_cameras) {
      text += fmt::format("\nskipped  {}", name);
    }
  }
  text += fmt::format("\ncameras  {}\n", episode.num_cameras());
  info["cameras"] = nlohmann::json::array();
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const CameraIntrinsics& k = camera.intrinsics;
    const DepthStats& s = stats[c];
    const double scale = camera.depth_scale_m;
    const Eigen::Isometry3d pose = camera.WorldFromCamera(episode.frames.front());
    const Eigen::Vector3d centre = pose.translation(), forward = pose.linear().col(2);
    nlohmann::json entry = {{"name", camera.name}, {"width", k.width}, {"height", k.height}, {"fx", k.fx},
                            {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
                            {"distortion_model", DistortionModelName(k.distortion_model)},
                            {"distortion", k.distortion}, {"depth_scale_m", scale}, {"moving", camera.is_moving()},
                            {"has_masks", episode.has_masks(c)}, {"centre_in_world_m", {centre.x(), centre.y(), centre.z()}},
                            {"depth_frames_sampled", s.frames},
                            {"depth_valid_fraction", s.pixels ? static_cast<double>(s.valid) / s.pixels : 0.0}};
    text += fmt::format("  {:<8} {}x{}  fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f}  distortion {}  depth scale {} m{}\n",
                        camera.name, k.width, k.height, k.fx, k.fy, k.cx, k.cy, DistortionModelName(k.distortion_model),
                        scale, episode.has_masks(c) ? "  masks" : "");
    text += fmt::format("           pose {} at ({:.3f}, {:.3f}, {:.3f}) m looking ({:.2f}, {:.2f}, {:.2f})\n",
                        camera.is_moving() ? "moving, first frame" : "static", centre.x(), centre.y(), centre.z(),
                        forward.x(), forward.y(), forward.z());
    if (s.valid > 0) {
      const double min_m = s.Quantile(0) * scale, median_m = s.Quantile(0.5) * scale, max_m = s.Quantile(1) * scale;
      entry["depth_min_m"] = min_m;
      entry["depth_median_m"] = median_m;
      entry["depth_max_m"] = max_m;
      text += fmt::format("           depth valid {:.1f} %, min {:.3f} m, median {:.3f} m, max {:.3f} m ({} frames)\n",
                          100.0 * s.valid / s.pixels, min_m, median_m, max_m, s.frames);
    } else {
      text += fmt::format("           depth: no valid pixels in {} frames\n", s.frames);
    }
    info["cameras"].push_back(entry);
  }
  // Rig summary: distances between camera centres (at the first frame for moving cameras).
  if (episode.num_cameras() > 1) {
    text += "rig      baselines:";
    info["baselines_m"] = nlohmann::json::array();
    for (int a = 0; a < episode.num_cameras(); ++a) {
      for (int b = a + 1; b < episode.num_cameras(); ++b) {
        const auto& ca = episode.rig.cameras[a];
        const auto& cb = episode.rig.cameras[b];
        const double distance = (ca.WorldFromCamera(episode.frames.front()).translation() -
                                 cb.WorldFromCamera(episode.frames.front()).translation()).norm();
        text += fmt::format(" {}-{} {:.3f} m", ca.name, cb.name, distance);
        info["baselines_m"].push_back({{"a", ca.name}, {"b", cb.name}, {"distance_m", distance}});
      }
    }
    text += "\n";
  }
  std::fputs(text.c_str(), stdout);
  if (!args.json.empty()) WriteSummary(info, args.json);
}

}  // namespace

void AddInfoCommand(CLI::App* app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub = app->add_subcommand("info", "Describe an episode: cameras, resolutions, frame counts, depth "
                                              "statistics, rig summary.");
  sub->add_option("EPISODE", args->episode, "Episode folder (P4D layout with rig.yaml, or TUM RGB-D layout)")->required();
  sub->add_option("--depth-frames", args->depth_frames, "Frames sampled (evenly) for depth statistics; 0 = all")
      ->capture_default_str();
  sub->add_option("--json", args->json, "Also write the information as JSON to this file");
  AddOptionFlags(sub, &args->episode_options);
  sub->callback([args] { RunInfo(*args); });
}

}  // namespace p4d::cli
