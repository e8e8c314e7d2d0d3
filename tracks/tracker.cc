#include "tracks/tracker.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "core/random.h"
#include "core/yaml_fields.h"
#include "tracks/farthest_points.h"

namespace p4d {
namespace fs = std::filesystem;

void TrackerOptions::Check() const {
  CheckOption(num_points >= 1 && num_points <= 100000, "TrackerOptions", "num_points", num_points,
              "must be in [1, 100000]");
  CheckOption(foreground_share >= 0 && foreground_share <= 1, "TrackerOptions", "foreground_share", foreground_share,
              "must be in [0, 1]");
  CheckOption(query_frame >= 0, "TrackerOptions", "query_frame", query_frame, "must be >= 0");
  CheckOption(min_depth_m >= 0 && max_depth_m > min_depth_m, "TrackerOptions", "max_depth_m", max_depth_m,
              "must be > min_depth_m >= 0");
  CheckOption(edge_jump_rel > 0, "TrackerOptions", "edge_jump_rel", edge_jump_rel, "must be > 0");
  CheckOption(lk_window_px >= 5 && lk_window_px <= 61 && lk_window_px % 2 == 1, "TrackerOptions", "lk_window_px",
              lk_window_px, "must be odd, in [5, 61]");
  CheckOption(lk_levels >= 0 && lk_levels <= 6, "TrackerOptions", "lk_levels", lk_levels, "must be in [0, 6]");
  CheckOption(max_fb_error_px > 0, "TrackerOptions", "max_fb_error_px", max_fb_error_px, "must be > 0");
  CheckOption(depth_margin_m >= 0 && depth_margin_rel >= 0, "TrackerOptions", "depth_margin_m", depth_margin_m,
              "margins must be >= 0");
  CheckOption(rigidity_tolerance_m >= 0, "TrackerOptions", "rigidity_tolerance_m", rigidity_tolerance_m,
              "must be >= 0 (0 = off)");
  CheckOption(still_px >= 0, "TrackerOptions", "still_px", still_px, "must be >= 0");
  CheckOption(neighbours >= 3 && neighbours <= 64, "TrackerOptions", "neighbours", neighbours, "must be in [3, 64]");
}

namespace {

using Vec3 = Eigen::Vector3d;

struct View {
  cv::Mat grey;             // 8-bit
  DepthImage depth;
  LabelImage mask;          // empty without masks
  Eigen::Isometry3d world_from_camera;
  Eigen::Isometry3d camera_from_world;
  double depth_scale_m = 0;
};

View LoadView(const Episode& episode, int camera, int frame_index) {
  RgbdFrame frame = LoadFrame(episode, camera, frame_index);
  View view;
  cv::Mat rgb(frame.color.height, frame.color.width, CV_8UC3, frame.color.rgb.data());
  cv::cvtColor(rgb, view.grey, cv::COLOR_RGB2GRAY);
  view.depth = std::move(frame.depth);
  view.mask = std::move(frame.mask);
  const RigCamera& rig_camera = episode.rig.cameras[camera];
  view.world_from_camera = rig_camera.WorldFromCamera(episode.frames[frame_index]);
  view.camera_from_world = view.world_from_camera.inverse();
  view.depth_scale_m = rig_camera.depth_scale_m;
  return view;
}

// Depth (metres) at pixel (u, v) of its 3 x 3 neighbourhood nearest `expected_m` (or the centre's when there is no
// expectation); 0 when none is valid. Also reports whether the neighbourhood straddles a depth edge.
double DepthNear(const View& view, int u, int v, double expected_m, double edge_jump_rel, bool* on_edge) {
  double best = 0, low = 1e9, high = 0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int x = std::clamp(u + du, 0, view.depth.width - 1), y = std::clamp(v + dv, 0, view.depth.height - 1);
      const double z = view.depth.at(x, y) * view.depth_scale_m;
      if (z <= 0) continue;
      low = std::min(low, z);
      high = std::max(high, z);
      const double target = expected_m > 0 ? expected_m : view.depth.at(u, v) * view.depth_scale_m;
      if (best == 0 || std::abs(z - target) < std::abs(best - target)) best = z;
    }
  }
  if (on_edge != nullptr) *on_edge = high > 0 && high - low > edge_jump_rel * low;
  return best;
}

struct Candidate {
  Vec3 world;
  bool foreground;
  uint16_t mask;
};

// Mask value -> label from a rendered episode's masks.yaml (absent: every non-zero value is "object").
std::map<int, PointLabel> MaskLabels(const Episode& episode) {
  std::map<int, PointLabel> labels;
  const fs::path path = fs::path(episode.path) / "masks.yaml";
  if (!fs::exists(path)) return labels;
  const YAML::Node root = LoadYaml(path.string());
  const YAML::Node values = root["values"];
  if (!values.IsSequence()) throw InputError(path.string(), "values", "a list of {value, body, label}", Describe(values));
  for (size_t i = 0; i < values.size(); ++i) {
    const Fields fields(path.string(), "values[" + std::to_string(i) + "]");
    const std::string label = fields.Get<std::string>(values[i], "label", "robot or object");
    labels[fields.Get<int>(values[i], "value", "a mask value")] =
        label == "robot" ? PointLabel::kRobot : PointLabel::kObject;
  }
  return labels;
}

// Rigid transform (Kabsch) taking `from` to `to`.
Eigen::Isometry3d FitRigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    a += from[i];
    b += to[i];
  }
  a /= static_cast<double>(from.size());
  b /= static_cast<double>(to.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) h += (from[i] - a) * (to[i] - b).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixV() * svd.matrixU().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d v = svd.matrixV();
    v.col(2) *= -1;
    r = v * svd.matrixU().transpose();
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = b - r * a;
  return t;
}

}  // namespace

TrackerResult RunTrack(const Episode& episode, const TrackerOptions& options, const Tracks* queries,
                       Progress* progress) {
  options.Check();
  const int num_frames = episode.num_frames(), num_cameras = episode.num_cameras();
  int query_frame = options.query_frame;
  if (queries != nullptr) {
    if (queries->num_frames != num_frames) {
      throw InputError("queries", "frames", std::to_string(num_frames) + " frames like the episode",
                       std::to_string(queries->num_frames));
    }
    query_frame = queries->query_frame.empty() ? 0 : queries->query_frame[0];
    for (int32_t q : queries->query_frame) {
      if (q != query_frame) {
        throw InputError("queries", "query_frame", "one query frame for every point (this tracker version)",
                         "several");
      }
    }
  }
  if (query_frame >= num_frames) {
    throw InputError("TrackerOptions.query_frame = " + std::to_string(query_frame) + " (the episode has " +
                     std::to_string(num_frames) + " frames)");
  }
  const std::map<int, PointLabel> mask_labels = MaskLabels(episode);

  // ---- queries ----
  std::vector<View> views(num_cameras);
  for (int c = 0; c < num_cameras; ++c) views[c] = LoadView(episode, c, query_frame);
  std::vector<Vec3> query;
  std::vector<uint8_t> labels;
  std::vector<bool> foreground;
  TrackerResult result;
  if (queries != nullptr) {
    for (int n = 0; n < queries->num_points; ++n) {
      query.push_back(queries->point(query_frame, n).cast<double>());
      labels.push_back(queries->label[n]);
      foreground.push_back(queries->label[n] == static_cast<uint8_t>(PointLabel::kRobot) ||
                           queries->label[n] == static_cast<uint8_t>(PointLabel::kObject));
    }
  } else {
    std::vector<Vec3> fg, bg;
    std::vector<uint16_t> fg_mask;
    bool any_mask = false;
    for (int c = 0; c < num_cameras; ++c) {
      const View& view = views[c];
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      any_mask = any_mask || !view.mask.data.empty();
      for (int v = 1; v + 1 < view.depth.height; v += 2) {  // every other pixel: plenty of candidates
        for (int u = 1; u + 1 < view.depth.width; u += 2) {
          const double z = view.depth.at(u, v) * view.depth_scale_m;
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
            fg.push_back(world);
            fg_mask.push_back(m);
          } else {
            bg.push_back(world);
          }
        }
      }
    }
    if (fg.empty() && bg.empty()) {
      throw InputError(episode.path, "query frame " + std::to_string(query_frame),
                       "pixels with valid depth inside the workspace", "none");
    }
    Random random{options.seed};
    // FPS over at most 20000 random candidates per class keeps sampling fast.
    auto subsample = [&](std::vector<Vec3>* points, std::vector<uint16_t>* masks) {
      if (points->size() <= 20000) return;
      std::vector<Vec3> kept;
      std::vector<uint16_t> kept_masks;
      for (size_t i = 0; i < points->size(); ++i) {
        if (random.Uniform() * points->size() < 20000) {
          kept.push_back((*points)[i]);
          if (masks != nullptr) kept_masks.push_back((*masks)[i]);
        }
      }
      *points = kept;
      if (masks != nullptr) *masks = kept_masks;
    };
    subsample(&fg, &fg_mask);
    subsample(&bg, nullptr);
    int n_fg = static_cast<int>(std::lround(options.num_points * options.foreground_share));
    n_fg = std::min<int>(n_fg, static_cast<int>(fg.size()));
    const int n_bg = std::min<int>(options.num_points - n_fg, static_cast<int>(bg.size()));
    if (n_bg < options.num_points - n_fg) n_fg = std::min<int>(options.num_points - n_bg, static_cast<int>(fg.size()));
    for (size_t i : FarthestPoints(fg, n_fg, &random)) {
      query.push_back(fg[i]);
      const auto it = mask_labels.find(fg_mask[i]);
      labels.push_back(static_cast<uint8_t>(it != mask_labels.end() ? it->second : PointLabel::kObject));
      foreground.push_back(true);
    }
    for (size_t i : FarthestPoints(bg, n_bg, &random)) {
      query.push_back(bg[i]);
      labels.push_back(static_cast<uint8_t>(any_mask ? PointLabel::kBackground : PointLabel::kUnknown));
      foreground.push_back(false);
    }
  }
  const int n = static_cast<int>(query.size());

  // Neighbour lists among the query points of the same class.
  std::vector<std::vector<int>> neighbours(n);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> by_distance;
    for (int j = 0; j < n; ++j) {
      if (j != i && foreground[j] == foreground[i] && labels[j] == labels[i]) {
        by_distance.emplace_back((query[j] - query[i]).squaredNorm(), j);
      }
    }
    const size_t k = std::min<size_t>(options.neighbours, by_distance.size());
    std::partial_sort(by_distance.begin(), by_distance.begin() + k, by_distance.end());
    for (size_t j = 0; j < k; ++j) neighbours[i].push_back(by_distance[j].second);
  }

  Tracks& tracks = result.tracks;
  tracks = Tracks::Zeros(num_frames, n);
  for (int i = 0; i < n; ++i) {
    tracks.label[i] = labels[i];
    tracks.query_frame[i] = query_frame;
    result.summary.foreground_points += foreground[i] ? 1 : 0;
  }
  for (const RigCamera& camera : episode.rig.cameras) tracks.camera_names.push_back(camera.name);
  tracks.visible_per_camera.assign(static_cast<size_t>(num_cameras) * num_frames * n, 0);
  tracks.frame_numbers = episode.frames;
  tracks.timestamps_s = episode.timestamps_s;
  const size_t pairs = static_cast<size_t>(num_frames) * n;
  auto vis = [&](int c, int t, int i) -> uint8_t& { return tracks.visible_per_camera[c * pairs + static_cast<size_t>(t) * n + i]; };

  // Visibility at the query frame: the point's depth matches the camera's depth where it projects.
  auto depth_check = [&](const View& view, const CameraIntrinsics& k, const Vec3& world, Eigen::Vector2d* pixel,
                         double* observed, double* predicted) {
    const Vec3 p = view.camera_from_world * world;
    if (p.z() <= 0) return false;
    *pixel = k.Project(p);
    const int u = static_cast<int>(std::lround(pixel->x())), v = static_cast<int>(std::lround(pixel->y()));
    if (u < 0 || v < 0 || u >= view.depth.width || v >= view.depth.height) return false;
    *predicted = p.z();
    *observed = DepthNear(view, u, v, p.z(), options.edge_jump_rel, nullptr);
    return *observed > 0;
  };
  // Background queries (outside the masks) of an episode whose cameras are all fixed are the static scene: they
  // keep their position and only their visibility is decided, frame by frame, by the depth check.
  bool all_fixed = true;
  for (const RigCamera& camera : episode.rig.cameras) all_fixed = all_fixed && !camera.is_moving();
  bool have_masks = true;
  for (int c = 0; c < num_cameras; ++c) have_masks = have_masks && episode.has_masks(c);
  std::vector<bool> held_static(n, false);
  for (int i = 0; i < n; ++i) {
    held_static[i] = options.static_background && all_fixed && (have_masks || queries != nullptr) && !foreground[i];
  }
  std::vector<Vec3> position = query;
  std::vector<Vec3> velocity(n, Vec3::Zero());  // per step, for the flow's initial guess
  for (int c = 0; c < num_cameras; ++c) {
    const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector2d pixel;
      double observed = 0, predicted = 0;
      if (depth_check(views[c], k, position[i], &pixel, &observed, &predicted) &&
          std::abs(observed - predicted) <= options.depth_margin_m + options.depth_margin_rel * predicted) {
        vis(c, query_frame, i) = 1;
      }
    }
  }
  for (int i = 0; i < n; ++i) tracks.point(query_frame, i) = position[i].cast<float>();

  // ---- one step t -> next ----
  TrackerSummary& summary = result.summary;
  auto step = [&](int t, int next, std::vector<View>& current) {
    std::vector<View> upcoming(num_cameras);
    for (int c = 0; c < num_cameras; ++c) upcoming[c] = LoadView(episode, c, next);
    std::vector<Vec3> sum(n, Vec3::Zero());
    std::vector<int> count(n, 0);
    for (int c = 0; c < num_cameras; ++c) {
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      std::vector<cv::Point2f> from, to, back;
      std::vector<int> which;
      for (int i = 0; i < n; ++i) {
        if (!vis(c, t, i) || held_static[i]) continue;
        const Vec3 p = current[c].camera_from_world * position[i];
        if (p.z() <= 0) continue;
        const Eigen::Vector2d px = k.Project(p);
        from.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
        // The flow starts from a constant-velocity prediction of the point.
        const Vec3 ahead = upcoming[c].camera_from_world * (position[i] + velocity[i]);
        const Eigen::Vector2d guess = ahead.z() > 0 ? k.Project(ahead) : px;
        to.emplace_back(static_cast<float>(guess.x()), static_cast<float>(guess.y()));
        which.push_back(i);
      }
      if (!from.empty()) {
        std::vector<uchar> status, back_status;
        std::vector<float> error;
        const cv::Size window(options.lk_window_px, options.lk_window_px);
        const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
        cv::calcOpticalFlowPyrLK(current[c].grey, upcoming[c].grey, from, to, status, error, window,
                                 options.lk_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
        cv::calcOpticalFlowPyrLK(upcoming[c].grey, current[c].grey, to, back, back_status, error, window,
                                 options.lk_levels, criteria);
        for (size_t j = 0; j < which.size(); ++j) {
          const int i = which[j];
          const double fb = std::hypot(back[j].x - from[j].x, back[j].y - from[j].y);
          const int u = static_cast<int>(std::lround(to[j].x)), v = static_cast<int>(std::lround(to[j].y));
          if (!status[j] || !back_status[j] || fb > options.max_fb_error_px || u < 0 || v < 0 ||
              u >= upcoming[c].depth.width || v >= upcoming[c].depth.height) {
            ++summary.flow_rejected;
            continue;
          }
          const double predicted = (upcoming[c].camera_from_world * position[i]).z();
          const double observed = DepthNear(upcoming[c], u, v, predicted, options.edge_jump_rel, nullptr);
          const double margin = options.depth_margin_m + options.depth_margin_rel * predicted;
          if (observed <= 0 || observed < predicted - margin) {
            ++summary.occluded;
            continue;
          }
          if (observed > predicted + margin) {
            ++summary.slipped;
            continue;
          }
          // A point that did not move in the image (and whose depth agrees) keeps its position: re-lifting it
          // every frame would random-walk it along slanted surfaces by the flow's sub-pixel noise.
          const bool still = std::hypot(to[j].x - from[j].x, to[j].y - from[j].y) < options.still_px &&
                             std::abs(observed - predicted) < margin;
          Vec3 ray;
          if (!k.PixelToRay(Eigen::Vector2d(to[j].x, to[j].y), &ray)) continue;
          sum[i] += still ? position[i] : Vec3(upcoming[c].world_from_camera * (observed * ray));
          ++count[i];
          vis(c, next, i) = 1;
        }
      }
    }
    // Fusion, then neighbours for the points no camera kept.
    std::vector<Vec3> updated = position;
    std::vector<bool> seen(n, false);
    for (int i = 0; i < n; ++i) {
      if (held_static[i]) {
        seen[i] = true;  // stays; its visibility comes from the depth check below
        continue;
      }
      if (count[i] > 0) {
        updated[i] = sum[i] / count[i];
        seen[i] = true;
      }
    }
    // Local rigidity: a point whose own update disagrees with the rigid motion of its seen neighbours by more
    // than rigidity_tolerance_m has slipped or been dragged; it takes its neighbours' motion instead.
    if (options.rigidity_tolerance_m > 0) {
      std::vector<Vec3> consensus = updated;
      for (int i = 0; i < n; ++i) {
        if (!seen[i] || held_static[i]) continue;
        std::vector<Vec3> from, to;
        for (int j : neighbours[i]) {
          if (seen[j]) {
            from.push_back(position[j]);
            to.push_back(updated[j]);
          }
        }
        if (from.size() < 4) continue;
        const Vec3 predicted = FitRigid(from, to) * position[i];
        if ((predicted - updated[i]).norm() > options.rigidity_tolerance_m) {
          consensus[i] = predicted;
          ++summary.rigidity_corrected;
        }
      }
      updated = consensus;
    }
    for (int i = 0; i < n; ++i) {
      if (seen[i]) continue;
      std::vector<Vec3> from, to;
      for (int j : neighbours[i]) {
        if (seen[j]) {
          from.push_back(position[j]);
          to.push_back(updated[j]);
        }
      }
      if (from.size() >= 3) {
        updated[i] = FitRigid(from, to) * position[i];
      } else if (!from.empty()) {
        Vec3 shift = Vec3::Zero();
        for (size_t j = 0; j < from.size(); ++j) shift += to[j] - from[j];
        updated[i] = position[i] + shift / static_cast<double>(from.size());
      }
      ++summary.propagated;
    }
    for (int i = 0; i < n; ++i) velocity[i] = updated[i] - position[i];
    position = updated;
    // Re-acquisition: a camera that lost the point sees it again where its estimate meets matching depth.
    for (int c = 0; c < num_cameras; ++c) {
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      for (int i = 0; i < n; ++i) {
        if (vis(c, next, i)) continue;
        Eigen::Vector2d pixel;
        double observed = 0, predicted = 0;
        if (depth_check(upcoming[c], k, position[i], &pixel, &observed, &predicted) &&
            std::abs(observed - predicted) <= options.depth_margin_m + options.depth_margin_rel * predicted) {
          vis(c, next, i) = 1;
          if (!held_static[i]) ++summary.reacquired;
        }
      }
    }
    for (int i = 0; i < n; ++i) tracks.point(next, i) = position[i].cast<float>();
    current = std::move(upcoming);
  };

  ProgressStart(progress, "track", num_frames - 1);
  std::vector<View> current = views;
  for (int t = query_frame; t + 1 < num_frames; ++t) {
    step(t, t + 1, current);
    ProgressAdvance(progress);
  }
  position = query;
  std::fill(velocity.begin(), velocity.end(), Vec3::Zero());
  current = std::move(views);
  for (int t = query_frame; t > 0; --t) {
    step(t, t - 1, current);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);

  // Overall visibility and the summary.
  summary.frames = num_frames;
  summary.points = n;
  summary.cameras = tracks.camera_names;
  for (int c = 0; c < num_cameras; ++c) {
    int64_t seen = 0;
    for (size_t i = 0; i < pairs; ++i) {
      seen += tracks.visible_per_camera[c * pairs + i];
      tracks.visible[i] |= tracks.visible_per_camera[c * pairs + i];
    }
    summary.visible_fraction_per_camera.push_back(static_cast<double>(seen) / pairs);
  }
  int64_t visible = 0;
  for (uint8_t v : tracks.visible) visible += v;
  summary.visible_fraction = static_cast<double>(visible) / pairs;
  int background = 0;
  for (int i = 0; i < n; ++i) {
    if (foreground[i]) continue;
    summary.background_drift_m += (tracks.point(num_frames - 1, i) - tracks.point(query_frame, i)).cast<double>().norm();
    ++background;
  }
  if (background > 0) summary.background_drift_m /= background;
  return result;
}

}  // namespace p4d
