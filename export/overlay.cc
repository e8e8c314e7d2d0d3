#include "export/overlay.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/image.h"

namespace p4d {
namespace fs = std::filesystem;


namespace {

struct Projection {
  cv::Point2f pixel;
  bool inside = false;  // in front of the camera and within the image
};

}  // namespace

OverlaySummary RunOverlay(const Episode& episode, const Tracks& tracks, const OverlayOptions& options,
                          const std::string& out_folder, Progress* progress) {
  options.Check();
  const int T = episode.num_frames();
  if (tracks.num_frames != T) {
    throw InputError(episode.path, "frames", std::to_string(tracks.num_frames) + " frames (as the tracks)",
                     std::to_string(T));
  }
  std::vector<int> cameras;
  if (options.cameras.empty()) {
    for (int c = 0; c < episode.num_cameras(); ++c) cameras.push_back(c);
  }
  for (const std::string& name : options.cameras) {
    int index = -1;
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (episode.rig.cameras[c].name == name) index = c;
    }
    if (index < 0) throw InputError(episode.path + "/rig.yaml", "cameras", "a camera named '" + name + "'", "none");
    cameras.push_back(index);
  }
  // Evenly spaced track indices.
  std::vector<int> drawn;
  const int N = tracks.num_points, shown = std::min(N, options.max_drawn_points);
  for (int i = 0; i < shown; ++i) drawn.push_back(static_cast<int>(static_cast<int64_t>(i) * N / shown));
  std::vector<int> still_frames;
  for (int k = 0; k < options.num_stills; ++k) {
    still_frames.push_back(options.num_stills == 1 ? 0 : static_cast<int>(std::lround(k * (T - 1.0) / (options.num_stills - 1))));
  }

  fs::create_directories(out_folder);
  OverlaySummary summary;
  ProgressStart(progress, "overlay", static_cast<int64_t>(cameras.size()) * T);
  for (int c : cameras) {
    const RigCamera& camera = episode.rig.cameras[c];
    const int width = camera.intrinsics.width, height = camera.intrinsics.height;
    int camera_in_tracks = -1;
    for (size_t k = 0; k < tracks.camera_names.size(); ++k) {
      if (tracks.camera_names[k] == camera.name) camera_in_tracks = static_cast<int>(k);
    }
    auto visible = [&](int t, int n) {
      return camera_in_tracks >= 0
                 ? tracks.visible_per_camera[(static_cast<size_t>(camera_in_tracks) * T + t) * N + n] != 0
                 : tracks.is_visible(t, n);
    };
    const std::string video_path = (fs::path(out_folder) / (camera.name + ".avi")).string();
    std::vector<std::string> still_paths;
    for (int t : still_frames) {
      still_paths.push_back((fs::path(out_folder) / (camera.name + "_" + std::to_string(episode.frames[t]) + ".png")).string());
    }
    summary.files.push_back(video_path);
    summary.files.insert(summary.files.end(), still_paths.begin(), still_paths.end());
    bool complete = fs::exists(video_path);
    for (const std::string& p : still_paths) complete = complete && fs::exists(p);
    if (complete) {
      ProgressAdvance(progress, T);
      continue;
    }

    // Projections of the drawn tracks at every frame (small: T x shown).
    std::vector<Projection> projections(static_cast<size_t>(T) * shown);
    for (int t = 0; t < T; ++t) {
      const Eigen::Isometry3d camera_from_world = camera.WorldFromCamera(episode.frames[t]).inverse();
      for (int i = 0; i < shown; ++i) {
        const Eigen::Vector3d p = camera_from_world * tracks.point(t, drawn[i]).cast<double>();
        Projection& q = projections[static_cast<size_t>(t) * shown + i];
        if (p.z() <= 1e-6) continue;
        const Eigen::Vector2d pixel = camera.intrinsics.Project(p);
        q.pixel = cv::Point2f(static_cast<float>(pixel.x()), static_cast<float>(pixel.y()));
        q.inside = pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
      }
    }
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int v = 0; v < 256; ++v) ramp.at<uint8_t>(0, v) = static_cast<uint8_t>(v);
    cv::Mat palette;
    cv::applyColorMap(ramp, palette, cv::COLORMAP_PLASMA);

    AtomicFile video_file(video_path);
    const std::string video_temp = video_file.temp_path() + ".avi";  // OpenCV picks the container by extension
    cv::VideoWriter writer(video_temp, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), options.fps,
                           cv::Size(width, height));
    if (!writer.isOpened()) throw InputError(video_path, "file", "a writable MJPEG video", "cannot open");
    double visible_sum = 0, inside_sum = 0;
    for (int t = 0; t < T; ++t) {
      ColorImage color = LoadFrameColor(episode, c, t);
      cv::Mat rgb(color.height, color.width, CV_8UC3, color.rgb.data()), image;
      cv::cvtColor(rgb, image, cv::COLOR_RGB2BGR);
      int visible_count = 0, inside_count = 0;
      for (int i = 0; i < shown; ++i) {
        const Projection& now = projections[static_cast<size_t>(t) * shown + i];
        const int first = std::max(0, t - options.trail_frames);
        for (int s = first + 1; s <= t; ++s) {
          const Projection& a = projections[static_cast<size_t>(s - 1) * shown + i];
          const Projection& b = projections[static_cast<size_t>(s) * shown + i];
          if (!a.inside || !b.inside) continue;
          const int level = options.trail_frames > 0 ? 255 * (s - first) / std::max(1, t - first) : 255;
          const cv::Vec3b colour = palette.at<cv::Vec3b>(0, level);
          cv::line(image, a.pixel, b.pixel, cv::Scalar(colour[0], colour[1], colour[2]), 1, cv::LINE_AA);
        }
        if (!now.inside) continue;
        ++inside_count;
        if (visible(t, drawn[i])) {
          ++visible_count;
          const cv::Vec3b colour = palette.at<cv::Vec3b>(0, 255);
          cv::circle(image, now.pixel, 2, cv::Scalar(colour[0], colour[1], colour[2]), cv::FILLED, cv::LINE_AA);
        } else {
          cv::rectangle(image, now.pixel - cv::Point2f(2, 2), now.pixel + cv::Point2f(2, 2),
                        cv::Scalar(160, 160, 160), 1);
        }
      }
      visible_sum += inside_count > 0 ? static_cast<double>(visible_count) / inside_count : 0;
      inside_sum += static_cast<double>(inside_count) / shown;
      writer.write(image);
      for (size_t k = 0; k < still_frames.size(); ++k) {
        if (still_frames[k] != t || fs::exists(still_paths[k])) continue;
        std::vector<uint8_t> png;
        cv::imencode(".png", image, png);
        WriteFileAtomically(still_paths[k], std::string(png.begin(), png.end()));
        ++summary.files_written;
      }
      ProgressAdvance(progress);
    }
    writer.release();
    fs::rename(video_temp, video_file.temp_path());
    video_file.Commit();
    ++summary.files_written;
    summary.cameras.push_back(camera.name);
    summary.visible_drawn_fraction.push_back(visible_sum / T);
    summary.inside_fraction.push_back(inside_sum / T);
  }
  ProgressFinish(progress);
  return summary;
}

}  // namespace p4d
