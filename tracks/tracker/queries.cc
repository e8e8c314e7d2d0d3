#include "tracks/tracker/queries.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "core/text_lines.h"
#include "geometry/farthest_points.h"
#include "geometry/masks_file.h"

namespace p4d::tracker {
namespace {

constexpr int kCandidateStridePx = 2;       // every other pixel is a query candidate: plenty of them
constexpr size_t kMaxCandidates = 20000;    // farthest-point selection over at most this many per class
constexpr uint64_t kFrameSeedStep = 0x9e37ULL;  // each query frame's sampling seed: seed + this x frame

// Query candidates of one camera: world points of pixels with valid depth off depth edges inside the workspace,
// split by whether the mask marks them foreground.
void AddCandidates(const View& view, const CameraIntrinsics& k, const TrackerOptions& options, std::vector<Vec3>* fg,
                   std::vector<uint16_t>* fg_mask, std::vector<Vec3>* bg) {
  for (int v = 1; v + 1 < view.depth.height; v += kCandidateStridePx) {
    for (int u = 1; u + 1 < view.depth.width; u += kCandidateStridePx) {
      const double z = view.depth_m(u, v);
      if (z < options.min_depth_m || z > options.max_depth_m) continue;
      bool edge = false;
      DepthNear(view, u, v, 0, options.edge_jump_rel, &edge);
      if (edge) continue;
      Vec3 ray;
      if (!k.PixelToRay(Eigen::Vector2d(u, v), &ray)) continue;
      const Vec3 world = view.world_from_camera * (z * ray);
      bool inside = true;
      for (int i = 0; i < 3; ++i) {
        inside = inside && world[i] >= options.workspace_min_m[i] && world[i] <= options.workspace_max_m[i];
      }
      if (!inside) continue;
      const uint16_t m = view.mask.data.empty() ? 0 : view.mask.data[static_cast<size_t>(v) * view.mask.width + u];
      if (m != 0) {
        fg->push_back(world);
        fg_mask->push_back(m);
      } else {
        bg->push_back(world);
      }
    }
  }
}

// A seeded random subset of about kMaxCandidates of `points` (and their `masks`, when given).
void Subsample(Random* random, std::vector<Vec3>* points, std::vector<uint16_t>* masks) {
  if (points->size() <= kMaxCandidates) return;
  std::vector<Vec3> kept;
  std::vector<uint16_t> kept_masks;
  for (size_t i = 0; i < points->size(); ++i) {
    if (random->Uniform() * points->size() < kMaxCandidates) {
      kept.push_back((*points)[i]);
      if (masks != nullptr) kept_masks.push_back((*masks)[i]);
    }
  }
  *points = kept;
  if (masks != nullptr) *masks = kept_masks;
}

}  // namespace

std::map<int, MaskValue> ReadMaskValues(const Episode& episode) {
  std::map<int, MaskValue> masks;
  if (episode.masks_yaml.empty()) return masks;
  for (const MaskValueInfo& info : ReadMasksFile(episode.masks_yaml).values) {
    masks[info.value] = {info.label == MaskLabel::kRobot ? PointLabel::kRobot : PointLabel::kObject, info.body,
                         info.is_rigid()};
  }
  return masks;
}

// The label of mask value m (object when masks.yaml does not name it).
PointLabel LabelOf(const std::map<int, MaskValue>& masks, int m) {
  const auto it = masks.find(m);
  return it != masks.end() ? it->second.label : PointLabel::kObject;
}

QuerySet SampleQueries(const Episode& episode, const std::vector<View>& views, const TrackerOptions& options,
                       const std::map<int, MaskValue>& mask_values, int query_frame, int num_points) {
  std::vector<Vec3> fg, bg;
  std::vector<uint16_t> fg_mask;
  bool any_mask = false;
  for (int c = 0; c < episode.num_cameras(); ++c) {
    any_mask = any_mask || !views[c].mask.data.empty();
    AddCandidates(views[c], episode.rig.cameras[c].intrinsics, options, &fg, &fg_mask, &bg);
  }
  if (fg.empty() && bg.empty()) {
    throw InputError(episode.path, "query frame " + std::to_string(query_frame),
                     "pixels with valid depth inside the workspace", "none");
  }
  Random random{options.seed + kFrameSeedStep * static_cast<uint64_t>(query_frame)};
  Subsample(&random, &fg, &fg_mask);
  Subsample(&random, &bg, nullptr);
  int n_fg = static_cast<int>(std::lround(num_points * options.foreground_share));
  n_fg = std::min<int>(n_fg, static_cast<int>(fg.size()));
  const int n_bg = std::min<int>(num_points - n_fg, static_cast<int>(bg.size()));
  if (n_bg < num_points - n_fg) n_fg = std::min<int>(num_points - n_bg, static_cast<int>(fg.size()));
  QuerySet queries;
  for (size_t i : FarthestPoints(fg, n_fg, &random)) {
    queries.point.push_back(fg[i]);
    queries.label.push_back(static_cast<uint8_t>(LabelOf(mask_values, fg_mask[i])));
    queries.foreground.push_back(true);
    queries.segment.push_back(fg_mask[i]);
  }
  for (size_t i : FarthestPoints(bg, n_bg, &random)) {
    queries.point.push_back(bg[i]);
    queries.label.push_back(static_cast<uint8_t>(any_mask ? PointLabel::kBackground : PointLabel::kUnknown));
    queries.foreground.push_back(false);
    queries.segment.push_back(any_mask ? 0 : -1);
  }
  return queries;
}

QuerySet GivenQueries(const Tracks& queries, int query_frame) {
  QuerySet set;
  for (int n = 0; n < queries.num_points; ++n) {
    set.point.push_back(queries.point(query_frame, n).cast<double>());
    set.label.push_back(queries.label[n]);
    set.foreground.push_back(queries.label[n] == static_cast<uint8_t>(PointLabel::kRobot) ||
                             queries.label[n] == static_cast<uint8_t>(PointLabel::kObject));
    set.segment.push_back(-1);  // AssignSegments
  }
  return set;
}

void AssignSegments(const std::vector<RegistrationView>& cameras, const DepthMargin& margin, double edge_jump_rel,
                    QuerySet* queries) {
  QuerySet& q = *queries;
  const int n = q.size();
  for (int i = 0; i < n; ++i) {
    std::map<int, int> votes;
    int background_votes = 0;
    for (const RegistrationView& camera : cameras) {
      Eigen::Vector2d pixel;
      double observed = 0, predicted = 0;
      if (ProjectedDepth(*camera.view, *camera.intrinsics, q.point[i], edge_jump_rel, &pixel, &observed,
                         &predicted) &&
          std::abs(observed - predicted) <= margin.At(predicted)) {
        const int m = MaskAt(*camera.view, pixel.x(), pixel.y());
        if (m > 0 || !q.foreground[i]) ++votes[m];  // a foreground point on background pixels: an edge ...
        if (m == 0 && q.foreground[i]) ++background_votes;
      }
    }
    // ... unless every camera that sees it, two at least, sees it on the background: static scene.
    int foreground_votes = 0;
    for (const auto& [value, count] : votes) foreground_votes += count;
    if (q.foreground[i] && background_votes >= 2 && foreground_votes == 0) {
      q.foreground[i] = false;
      votes.clear();
      votes[0] = background_votes;
    }
    int best = 0;
    for (const auto& [value, count] : votes) {
      if (count > best) {
        best = count;
        q.segment[i] = value;
      }
    }
    if (!q.foreground[i] && q.segment[i] < 0) q.segment[i] = 0;
  }
  for (int i = 0; i < n; ++i) {
    if (q.segment[i] >= 0) continue;
    double nearest = kSegmentSearch_m * kSegmentSearch_m;
    int found = -1;
    for (int j = 0; j < n; ++j) {
      const double d = (q.point[j] - q.point[i]).squaredNorm();
      if (q.segment[j] > 0 && q.label[j] == q.label[i] && d < nearest) {
        nearest = d;
        found = q.segment[j];
      }
    }
    q.segment[i] = found;
  }
}

}  // namespace p4d::tracker

namespace p4d {

using tracker::LabelOf;
using tracker::MaskValue;
using tracker::ReadMaskValues;
using tracker::Vec3;

std::vector<PixelQuery> ReadPixelQueries(const std::string& path) {
  static const char* const kColumns[] = {"camera", "frame", "u", "v"};
  std::vector<PixelQuery> pixel_queries;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = "line " + std::to_string(line_number);
    std::vector<std::string> fields;
    std::istringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(Trim(field));
    if (!line.empty() && line.back() == ',') fields.push_back("");
    if (fields.size() != 4) {
      throw InputError(path, where, "4 fields camera,frame,u,v", std::to_string(fields.size()));
    }
    // A header row: the first line naming the columns, in this order.
    if (pixel_queries.empty() && std::find(fields.begin(), fields.end(), "camera") != fields.end()) {
      if (fields != std::vector<std::string>{"camera", "frame", "u", "v"}) {
        throw InputError(path, where + ": header", "camera,frame,u,v", "'" + line + "'");
      }
      return;
    }
    double numbers[3];
    for (int i = 0; i < 3; ++i) {
      char* end = nullptr;
      numbers[i] = std::strtod(fields[i + 1].c_str(), &end);
      if (fields[i + 1].empty() || *end != '\0' || !std::isfinite(numbers[i])) {
        throw InputError(path, where + ": " + kColumns[i + 1], "a number", "'" + fields[i + 1] + "'");
      }
    }
    // Ranges as numbers first: a huge value would wrap when made an int.
    if (!(numbers[0] >= 0 && numbers[0] <= std::numeric_limits<int>::max() && numbers[0] == std::floor(numbers[0]))) {
      throw InputError(path, "query " + std::to_string(pixel_queries.size() + 1) + ": frame",
                       "a whole frame index >= 0", "'" + fields[1] + "'");
    }
    PixelQuery query;
    query.camera = fields[0];
    query.frame = static_cast<int>(numbers[0]);
    query.u = numbers[1];
    query.v = numbers[2];
    pixel_queries.push_back(query);
  });
  if (pixel_queries.empty()) throw InputError(path, "rows", "at least one camera,frame,u,v row", "none");
  return pixel_queries;
}

Tracks PixelQueriesToTracks(const Episode& episode, const std::vector<PixelQuery>& pixel_queries,
                            const std::string& source) {
  const std::map<int, MaskValue> mask_values = ReadMaskValues(episode);
  Tracks tracks = Tracks::Zeros(episode.num_frames(), static_cast<int>(pixel_queries.size()));
  std::map<std::pair<int, int>, RgbdFrame> frames;  // decoded once per (camera, frame)
  for (size_t n = 0; n < pixel_queries.size(); ++n) {
    const PixelQuery& q = pixel_queries[n];
    const std::string where = source + ": query " + std::to_string(n + 1);
    int camera = -1;
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (episode.rig.cameras[c].name == q.camera) camera = c;
    }
    if (camera < 0) throw InputError(where, "camera", "a camera of the episode's rig", "'" + q.camera + "'");
    if (q.frame < 0 || q.frame >= episode.num_frames()) {
      throw InputError(where, "frame", "a frame index in [0, " + std::to_string(episode.num_frames()) + ")",
                       std::to_string(q.frame));
    }
    const RigCamera& rig_camera = episode.rig.cameras[camera];
    const CameraIntrinsics& k = rig_camera.intrinsics;
    const bool inside = q.u >= -0.5 && q.v >= -0.5 && q.u < k.width - 0.5 && q.v < k.height - 0.5;
    const int u = inside ? static_cast<int>(std::lround(q.u)) : -1, v = inside ? static_cast<int>(std::lround(q.v)) : -1;
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) {
      throw InputError(where, "u, v",
                       "a pixel inside the " + std::to_string(k.width) + " x " + std::to_string(k.height) +
                           " image of camera '" + q.camera + "'",
                       "(" + std::to_string(q.u) + ", " + std::to_string(q.v) + ")");
    }
    auto [it, inserted] = frames.try_emplace({camera, q.frame});
    if (inserted) it->second = LoadFrame(episode, camera, q.frame);
    const RgbdFrame& frame = it->second;
    const double z = frame.depth.at(u, v) * rig_camera.depth_scale_m;
    Vec3 ray;
    if (z <= 0 || !k.PixelToRay(Eigen::Vector2d(q.u, q.v), &ray)) {
      throw InputError(FrameDepthName(episode, camera, q.frame), "depth at (" + std::to_string(u) + ", " +
                                                                 std::to_string(v) + ")",
                       "a valid depth for " + where, "no depth");
    }
    const Vec3 world = rig_camera.WorldFromCamera(episode.frames[q.frame]) * (z * ray);
    for (int t = 0; t < tracks.num_frames; ++t) tracks.point(t, static_cast<int>(n)) = world.cast<float>();
    tracks.query_frame[n] = q.frame;
    const int m = frame.mask.data.empty() ? -1 : frame.mask.data[static_cast<size_t>(v) * frame.mask.width + u];
    if (m == 0) {
      tracks.label[n] = static_cast<uint8_t>(PointLabel::kBackground);
    } else if (m > 0) {
      tracks.label[n] = static_cast<uint8_t>(LabelOf(mask_values, m));
    }
  }
  return tracks;
}

}  // namespace p4d
