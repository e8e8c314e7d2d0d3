#include "tracks/static_gt.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/random.h"
#include "geometry/image.h"

namespace p4d {
namespace {

using Vec3 = Eigen::Vector3d;

// A pixel whose depth is valid and off depth edges (its 3 x 3 neighbourhood all valid, range within edge_jump_rel).
bool GoodQueryPixel(const DepthImage& depth, double scale_m, int u, int v, const StaticGroundTruthOptions& options) {
  const double z = depth.at(u, v) * scale_m;
  if (z < options.min_depth_m || z > options.max_depth_m) return false;
  double low = z, high = z;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const double d = depth.at(u + du, v + dv) * scale_m;
      if (d <= 0) return false;
      low = std::min(low, d);
      high = std::max(high, d);
    }
  }
  return high - low <= options.edge_jump_rel * low;
}

// num_points queries at the query frame: seeded, uniformly among the good pixels of every camera.
Tracks SampleStaticQueries(const Episode& episode, const StaticGroundTruthOptions& options) {
  struct Candidate {
    int camera, u, v;
  };
  std::vector<Candidate> candidates;
  std::vector<DepthImage> depths;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    depths.push_back(LoadFrameDepth(episode, c, options.query_frame));
    const DepthImage& depth = depths.back();
    for (int v = 1; v + 1 < depth.height; ++v) {
      for (int u = 1; u + 1 < depth.width; ++u) {
        if (GoodQueryPixel(depth, episode.rig.cameras[c].depth_scale_m, u, v, options)) candidates.push_back({c, u, v});
      }
    }
  }
  if (candidates.empty()) {
    throw InputError(episode.path, "frame index " + std::to_string(options.query_frame),
                     "pixels with valid depth off depth edges", "none");
  }
  const int n = std::min<int>(options.num_points, static_cast<int>(candidates.size()));
  Random random{options.seed};
  for (int k = 0; k < n; ++k) {  // partial Fisher-Yates: a seeded subset
    const size_t j = k + static_cast<size_t>(random.Uniform() * (candidates.size() - k));
    std::swap(candidates[k], candidates[j]);
  }
  Tracks queries = Tracks::Zeros(episode.num_frames(), n);
  for (int i = 0; i < n; ++i) {
    const Candidate& q = candidates[i];
    const RigCamera& camera = episode.rig.cameras[q.camera];
    Vec3 ray;
    P4D_CHECK(camera.intrinsics.PixelToRay(Eigen::Vector2d(q.u, q.v), &ray), "query pixels have rays");
    const double z = depths[q.camera].at(q.u, q.v) * camera.depth_scale_m;
    const Vec3 world = camera.WorldFromCamera(episode.frames[options.query_frame]) * (z * ray);
    queries.point(options.query_frame, i) = world.cast<float>();
    queries.query_frame[i] = options.query_frame;
    queries.label[i] = static_cast<uint8_t>(PointLabel::kBackground);
  }
  return queries;
}

}  // namespace

void StaticGroundTruthOptions::Check() const {
  CheckFields(*this, "StaticGroundTruthOptions");
  CheckOption(max_depth_m > min_depth_m, "StaticGroundTruthOptions", "max_depth_m", max_depth_m,
              "must be > min_depth_m");
}

StaticGroundTruthResult RunStaticGroundTruth(const StaticGroundTruthInput& input,
                                             const StaticGroundTruthOptions& options, Progress* progress) {
  options.Check();
  const Episode& episode = input.episode;
  const int num_frames = episode.num_frames(), num_cameras = episode.num_cameras();
  if (input.queries == nullptr && options.query_frame >= num_frames) {
    throw InputError("StaticGroundTruthOptions.query_frame = " + std::to_string(options.query_frame) +
                     " (the episode has " + std::to_string(num_frames) + " frames)");
  }
  if (input.queries != nullptr) {
    input.queries->Check("queries");
    if (input.queries->num_frames != num_frames) {
      throw InputError("queries", "frames", std::to_string(num_frames) + " frames like the episode",
                       std::to_string(input.queries->num_frames));
    }
  }
  const Tracks queries = input.queries != nullptr ? *input.queries : SampleStaticQueries(episode, options);
  const int n = queries.num_points;
  StaticGroundTruthResult result;
  Tracks& tracks = result.tracks;
  tracks = Tracks::Zeros(num_frames, n);
  tracks.label = queries.label;
  tracks.query_frame = queries.query_frame;
  tracks.frame_numbers = episode.frames;
  tracks.timestamps_s = episode.timestamps_s;
  for (const RigCamera& camera : episode.rig.cameras) tracks.camera_names.push_back(camera.name);
  tracks.visible_per_camera.assign(static_cast<size_t>(num_cameras) * num_frames * n, 0);
  std::vector<Vec3> world(n);
  for (int i = 0; i < n; ++i) world[i] = queries.point(queries.query_frame[i], i).cast<double>();
  ProgressStart(progress, "static ground truth", num_frames);
  std::vector<int64_t> seen(num_cameras, 0);
  StaticGroundTruthSummary::Hidden& hidden = result.summary.hidden;
  for (int t = 0; t < num_frames; ++t) {
    for (int c = 0; c < num_cameras; ++c) {
      const RigCamera& camera = episode.rig.cameras[c];
      const DepthImage depth = LoadFrameDepth(episode, c, t);
      const Eigen::Isometry3d camera_from_world = camera.WorldFromCamera(episode.frames[t]).inverse();
      for (int i = 0; i < n; ++i) {
        const Vec3 p = camera_from_world * world[i];
        Eigen::Vector2d pixel(-1, -1);
        if (p.z() > 0) pixel = camera.intrinsics.Project(p);
        const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
        if (p.z() <= 0 || u < 0 || v < 0 || u >= depth.width || v >= depth.height) {
          ++hidden.outside_image;
          continue;
        }
        const double observed = depth.at(u, v) * camera.depth_scale_m;
        const double tolerance = options.depth_tolerance_m + options.depth_tolerance_rel * p.z();
        if (observed <= 0) {
          ++hidden.no_depth;
          continue;
        }
        if (std::abs(observed - p.z()) > tolerance) {
          ++(observed < p.z() ? hidden.nearer : hidden.farther);
          continue;
        }
        tracks.visible_in(c, t, i) = 1;
        tracks.visible[static_cast<size_t>(t) * n + i] = 1;
        ++seen[c];
      }
    }
    for (int i = 0; i < n; ++i) tracks.point(t, i) = world[i].cast<float>();
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  StaticGroundTruthSummary& s = result.summary;
  s.frames = num_frames;
  s.points = n;
  const double pairs = static_cast<double>(num_frames) * std::max(n, 1);
  for (int c = 0; c < num_cameras; ++c) s.visible_fraction_per_camera.push_back(seen[c] / pairs);
  s.visible_fraction = std::count(tracks.visible.begin(), tracks.visible.end(), 1) / pairs;
  return result;
}

Tracks StaticTracksInCamera(const Tracks& static_tracks, const Episode& episode, int camera, PointLabel label) {
  P4D_CHECK(static_tracks.num_frames == episode.num_frames(), "the tracks are of the episode's frames");
  P4D_CHECK(camera >= 0 && camera < episode.num_cameras(), "the camera is one of the episode's");
  Tracks tracks = static_tracks;
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  for (int t = 0; t < tracks.num_frames; ++t) {
    const Eigen::Isometry3f camera_from_world = rig_camera.WorldFromCamera(episode.frames[t]).inverse().cast<float>();
    for (int i = 0; i < tracks.num_points; ++i) tracks.point(t, i) = camera_from_world * tracks.point(t, i);
  }
  std::fill(tracks.label.begin(), tracks.label.end(), static_cast<uint8_t>(label));
  return tracks;
}

}  // namespace p4d
