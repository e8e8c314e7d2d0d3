#include "geometry/segment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "geometry/image.h"

namespace p4d {
namespace fs = std::filesystem;

void SegmentOptions::Check() const {
  CheckOption(background_quantile > 0 && background_quantile <= 1, "SegmentOptions", "background_quantile",
              background_quantile, "must be in (0, 1]");
  CheckOption(margin_m >= 0, "SegmentOptions", "margin_m", margin_m, "must be >= 0");
  CheckOption(margin_rel >= 0, "SegmentOptions", "margin_rel", margin_rel, "must be >= 0");
  CheckOption(max_model_frames >= 1 && max_model_frames <= 10000, "SegmentOptions", "max_model_frames",
              max_model_frames, "must be in [1, 10000]");
  CheckOption(opening_px >= 0 && opening_px <= 10, "SegmentOptions", "opening_px", opening_px, "must be in [0, 10]");
}

SegmentSummary RunSegment(const Episode& episode, const SegmentOptions& options, const std::string& out_folder,
                          Progress* progress) {
  options.Check();
  for (const RigCamera& camera : episode.rig.cameras) {
    if (camera.is_moving()) {
      throw InputError(episode.path, "camera '" + camera.name + "'",
                       "a fixed camera (a depth background model needs one)", "a moving camera");
    }
    if (fs::exists(fs::path(out_folder) / camera.name / "mask")) {
      throw InputError((fs::path(out_folder) / camera.name / "mask").string(), "masks",
                       "no masks there yet (existing masks are never overwritten)", "a mask folder");
    }
  }
  const int frames = episode.num_frames();
  const int model_frames = std::min(frames, options.max_model_frames);
  SegmentSummary summary;
  summary.frames = frames;
  summary.model_frames = model_frames;
  ProgressStart(progress, "segment", static_cast<int64_t>(episode.num_cameras()) * (model_frames + frames));
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    const int width = camera.intrinsics.width, height = camera.intrinsics.height;
    const size_t pixels = static_cast<size_t>(width) * height;
    // Background: per pixel, the quantile of its valid depths over evenly sampled frames.
    std::vector<std::vector<uint16_t>> samples(model_frames);
    for (int k = 0; k < model_frames; ++k) {
      const int f = static_cast<int>(static_cast<int64_t>(k) * frames / model_frames);
      samples[k] = LoadDepthImage(episode.files[c][f].depth).data;
      ProgressAdvance(progress);
    }
    std::vector<double> background_m(pixels, 0);
    std::vector<uint16_t> values;
    int64_t with_background = 0;
    for (size_t i = 0; i < pixels; ++i) {
      values.clear();
      for (int k = 0; k < model_frames; ++k) {
        if (samples[k][i] != 0) values.push_back(samples[k][i]);
      }
      if (values.empty()) continue;
      const size_t rank = std::min(values.size() - 1,
                                   static_cast<size_t>(std::floor(options.background_quantile * (values.size() - 1) + 0.5)));
      std::nth_element(values.begin(), values.begin() + rank, values.end());
      background_m[i] = values[rank] * camera.depth_scale_m;
      ++with_background;
    }
    samples.clear();
    summary.cameras.push_back(camera.name);
    summary.background_valid_fraction.push_back(static_cast<double>(with_background) / pixels);

    const fs::path mask_folder = fs::path(out_folder) / camera.name / "mask";
    const fs::path temp_folder = fs::path(out_folder) / camera.name / "mask.tmp";
    fs::remove_all(temp_folder);
    fs::create_directories(temp_folder);
    const cv::Mat kernel = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * options.opening_px + 1, 2 * options.opening_px + 1));
    int64_t foreground = 0;
    for (int f = 0; f < frames; ++f) {
      const DepthImage depth = LoadDepthImage(episode.files[c][f].depth);
      LabelImage mask;
      mask.width = width;
      mask.height = height;
      mask.data.assign(pixels, 0);
      cv::Mat m(height, width, CV_8UC1, cv::Scalar(0));
      for (size_t i = 0; i < pixels; ++i) {
        if (depth.data[i] == 0) continue;
        const double z = depth.data[i] * camera.depth_scale_m;
        // No background depth (always empty there before): anything that appears is in front of it.
        const double limit = background_m[i] > 0 ? background_m[i] - options.margin_m - options.margin_rel * background_m[i]
                                                 : std::numeric_limits<double>::infinity();
        if (z < limit) m.data[i] = 1;
      }
      if (options.opening_px > 0) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
      for (size_t i = 0; i < pixels; ++i) {
        mask.data[i] = m.data[i];
        foreground += m.data[i];
      }
      char name[32];
      std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(episode.frames[f]));
      SaveLabelPng(mask, (temp_folder / name).string());
      ProgressAdvance(progress);
    }
    // The mask folder appears complete or not at all.
    fs::rename(temp_folder, mask_folder);
    summary.foreground_fraction.push_back(static_cast<double>(foreground) / (pixels * static_cast<double>(frames)));
  }
  ProgressFinish(progress);
  return summary;
}

}  // namespace p4d
