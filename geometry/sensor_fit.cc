#include "geometry/sensor_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace p4d {
namespace {

constexpr int64_t kMinValueCount = 20;  // a depth value counts as one the sensor reports when seen this often
constexpr int kMinBinValues = 5;        // a quantisation bin needs this many adjacent-value steps
constexpr int kNoiseStride = 3;         // every third pixel for the noise
constexpr double kRegularStep = 0.7;    // quantised steps: the lower quartile at least this x the median
constexpr size_t kMinQuantisedBins = 3; // c is fitted when at least this many bins are quantised

// `count` frame indices spread evenly over [0, last].
std::vector<int> Spread(int count, int last) {
  std::vector<int> chosen;
  const int n = std::min(count, last + 1);
  for (int k = 0; k < n; ++k) chosen.push_back(n == 1 ? 0 : static_cast<int>(std::lround(double(k) * last / (n - 1))));
  return chosen;
}

double Median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// The step between adjacent reported depth values, per depth bin, from a histogram of raw depth values.
void FitQuantisation(const std::array<int64_t, 65536>& histogram, double scale_m, double bin_m,
                     std::vector<QuantisationBin>* table, double* at_1m_m) {
  std::map<int, std::vector<double>> steps, depths;
  int previous = -1;
  for (int value = 1; value < 65536; ++value) {
    if (histogram[value] < kMinValueCount) continue;
    if (previous > 0) {
      const double z = previous * scale_m;
      const int bin = static_cast<int>(z / bin_m);
      steps[bin].push_back((value - previous) * scale_m);
      depths[bin].push_back(z);
    }
    previous = value;
  }
  std::vector<double> ratios;
  for (auto& [bin, s] : steps) {
    if (static_cast<int>(s.size()) < kMinBinValues) continue;
    const QuantisationBin q{Median(depths[bin]), Median(s)};
    table->push_back(q);
    // Quantisation shows as regular steps (a quarter of them at least 0.7 x the median) above the file's unit; a
    // few surfaces that leave gaps between the values they cover give irregular ones.
    std::nth_element(s.begin(), s.begin() + s.size() / 4, s.end());
    const bool regular = s[s.size() / 4] >= kRegularStep * q.step_m;
    if (q.step_m > 2 * scale_m && regular) ratios.push_back(q.step_m / (q.depth_m * q.depth_m));
  }
  *at_1m_m = ratios.size() < kMinQuantisedBins ? 0 : Median(ratios);
}

}  // namespace

double FitDepthQuantisation(const std::vector<const DepthImage*>& depths, double scale_m, double bin_m,
                            std::vector<QuantisationBin>* table) {
  auto histogram = std::make_unique<std::array<int64_t, 65536>>();
  histogram->fill(0);
  for (const DepthImage* depth : depths) {
    for (uint16_t z : depth->data) ++(*histogram)[z];
  }
  (*histogram)[0] = 0;
  std::vector<QuantisationBin> bins;
  double at_1m_m = 0;
  FitQuantisation(*histogram, scale_m, bin_m, &bins, &at_1m_m);
  if (table != nullptr) *table = std::move(bins);
  return at_1m_m;
}

SensorModel RunSensorFit(const Episode& episode, const SensorFitOptions& options, Progress* progress) {
  options.Check();
  const int frames = episode.num_frames();
  if (frames < 2) throw InputError(episode.path, "frames", "at least 2 (the noise compares frames)", std::to_string(frames));
  SensorModel model;
  const std::vector<int> pairs = Spread(options.frame_pairs, frames - 2);
  const std::vector<int> hole_frames = Spread(options.hole_frames, frames - 1);
  ProgressStart(progress, "sensor fit", episode.num_cameras() * static_cast<int64_t>(pairs.size() + hole_frames.size()));
  const cv::Mat window = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * options.edge_px + 1, 2 * options.edge_px + 1));
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    model.cameras.push_back(camera.name);
    const RayTable rays = RayTable::Compute(camera.intrinsics);
    std::vector<StillChange> changes;
    for (int f : pairs) {
      const RgbdFrame a = LoadFrame(episode, c, f), b = LoadFrame(episode, c, f + 1);
      AppendStillChanges({&a.depth, a.mask.data.empty() ? nullptr : &a.mask, camera.WorldFromCamera(episode.frames[f])},
                         {&b.depth, b.mask.data.empty() ? nullptr : &b.mask, camera.WorldFromCamera(episode.frames[f + 1])},
                         camera, rays, kNoiseStride, &changes);
      ProgressAdvance(progress);
    }
    model.noise.push_back(FitDepthNoise(std::move(changes)));
    auto histogram = std::make_unique<std::array<int64_t, 65536>>();
    histogram->fill(0);
    int64_t pixels = 0, holes = 0, edge = 0, dark = 0, edge_holes = 0, dark_holes = 0;
    for (int f : hole_frames) {
      const RgbdFrame frame = LoadFrame(episode, c, f);
      const DepthImage& d = frame.depth;
      cv::Mat grey;
      cv::cvtColor(cv::Mat(frame.color.height, frame.color.width, CV_8UC3, const_cast<uint8_t*>(frame.color.rgb.data())),
                   grey, cv::COLOR_RGB2GRAY);
      cv::Mat edges(d.height, d.width, CV_8U, cv::Scalar(0));
      for (int v = 0; v < d.height; ++v) {
        for (int u = 0; u < d.width; ++u) {
          const uint16_t z = d.at(u, v);
          ++(*histogram)[z];
          if (z == 0) continue;
          for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{0, 1}}) {
            if (u + du >= d.width || v + dv >= d.height) continue;
            const uint16_t n = d.at(u + du, v + dv);
            if (n == 0 || std::abs(int(n) - int(z)) > options.edge_jump_rel * std::min(n, z)) edges.at<uint8_t>(v, u) = 1;
          }
        }
      }
      cv::dilate(edges, edges, window);
      for (int v = 0; v < d.height; ++v) {
        for (int u = 0; u < d.width; ++u) {
          const bool hole = d.at(u, v) == 0, at_edge = edges.at<uint8_t>(v, u) != 0;
          const bool is_dark = !at_edge && grey.at<uint8_t>(v, u) < options.dark_grey;
          ++pixels;
          holes += hole;
          edge += at_edge;
          dark += is_dark;
          edge_holes += hole && at_edge;
          dark_holes += hole && is_dark;
        }
      }
      ProgressAdvance(progress);
    }
    (*histogram)[0] = 0;
    double at_1m = 0;
    std::vector<QuantisationBin> table;
    FitQuantisation(*histogram, camera.depth_scale_m, options.bin_m, &table, &at_1m);
    model.quantisation_at_1m_m.push_back(at_1m);
    model.quantisation.push_back(std::move(table));
    const double n = std::max<int64_t>(pixels, 1);
    model.holes.push_back(holes / n);
    model.edge_holes.push_back(edge_holes / n);
    model.dark_holes.push_back(dark_holes / n);
    model.other_holes.push_back((holes - edge_holes - dark_holes) / n);
    model.edge_pixels.push_back(edge / n);
    model.dark_pixels.push_back(dark / n);
  }
  ProgressFinish(progress);
  return model;
}

}  // namespace p4d
