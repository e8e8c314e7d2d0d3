#include "geometry/segment/fixed_background.h"

#include <algorithm>
#include <cmath>

namespace p4d::segment {

std::vector<double> DepthQuantile(const std::vector<std::vector<uint16_t>>& samples, double quantile,
                                  double depth_scale_m) {
  const size_t pixels = samples.empty() ? 0 : samples[0].size();
  std::vector<double> background_m(pixels, 0);
  std::vector<uint16_t> values;
  for (size_t i = 0; i < pixels; ++i) {
    values.clear();
    for (const std::vector<uint16_t>& sample : samples) {
      if (sample[i] != 0) values.push_back(sample[i]);
    }
    if (values.empty()) continue;
    const size_t rank =
        std::min(values.size() - 1, static_cast<size_t>(std::floor(quantile * (values.size() - 1) + 0.5)));
    std::nth_element(values.begin(), values.begin() + rank, values.end());
    background_m[i] = values[rank] * depth_scale_m;
  }
  return background_m;
}

int ModelFrame(int k, int frames, int model_frames) {
  return static_cast<int>(static_cast<int64_t>(k) * frames / model_frames);
}

std::vector<double> BackgroundDepth(const Episode& episode, int c, const SegmentOptions& options, int model_frames,
                                    Progress* progress) {
  const RigCamera& camera = episode.rig.cameras[c];
  const int frames = episode.num_frames();
  std::vector<std::vector<uint16_t>> samples(model_frames);
  for (int k = 0; k < model_frames; ++k) {
    samples[k] = LoadFrameDepth(episode, c, ModelFrame(k, frames, model_frames)).data;
    ProgressAdvance(progress);
  }
  return DepthQuantile(samples, options.background_quantile, camera.depth_scale_m);
}

}  // namespace p4d::segment
