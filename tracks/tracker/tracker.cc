#include "tracks/tracker/tracker.h"

#include <algorithm>
#include <map>

#include "core/error.h"
#include "tracks/tracker/frame_tracker.h"

namespace p4d {

void TrackerOptions::Check() const {
  CheckFields(*this, "TrackerOptions");
  CheckOption(!query_frames.empty(), "TrackerOptions", "query_frames", "(none)", "must name at least one frame");
  CheckOption(max_depth_m > min_depth_m, "TrackerOptions", "max_depth_m", max_depth_m, "must be > min_depth_m >= 0");
  CheckOption(lk_window_px % 2 == 1, "TrackerOptions", "lk_window_px", lk_window_px, "must be odd, in [5, 61]");
  CheckOption(point_lk_window_px % 2 == 1, "TrackerOptions", "point_lk_window_px", point_lk_window_px,
              "must be odd, in [5, 61]");
  CheckOption(depth_noise_at_1m_m >= 0 || depth_noise_at_1m_m == -1, "TrackerOptions", "depth_noise_at_1m_m",
              depth_noise_at_1m_m, "must be >= 0, or -1 to estimate it");
  CheckOption(depth_noise_floor_m >= 0 || depth_noise_floor_m == -1, "TrackerOptions", "depth_noise_floor_m",
              depth_noise_floor_m, "must be >= 0, or -1 to estimate it");
}

namespace {

// The counters of one query frame's pass added to the merged summary.
void MergeCounts(const TrackerSummary& g, TrackerSummary* s) {
  s->foreground_points += g.foreground_points;
  s->flow_rejected += g.flow_rejected;
  s->occluded += g.occluded;
  s->slipped += g.slipped;
  s->reacquired += g.reacquired;
  s->unseen_held += g.unseen_held;
  s->rigidity_corrected += g.rigidity_corrected;
  s->filter_restarts += g.filter_restarts;
  s->followed_observed += g.followed_observed;
  s->followed_by_neighbours += g.followed_by_neighbours;
  s->parts = std::max(s->parts, g.parts);
  s->kinematic_parts = std::max(s->kinematic_parts, g.kinematic_parts);
  s->kinematic_part_frames += g.kinematic_part_frames;
  s->joined_parts += g.joined_parts;
  s->part_fits_rigid += g.part_fits_rigid;
  s->part_fits_translation += g.part_fits_translation;
  s->part_relocalised += g.part_relocalised;
  s->part_frames_held += g.part_frames_held;
  s->template_matched += g.template_matched;
  s->template_rejected += g.template_rejected;
  s->off_segment += g.off_segment;
  s->depth_noise_at_1m_m = g.depth_noise_at_1m_m;
  s->depth_noise_floor_m = g.depth_noise_floor_m;
}

// The merged summary's visibility and drift, from the merged tracks (background = not robot or object).
void SummariseTracks(const Tracks& tracks, TrackerSummary* summary) {
  const size_t pairs = static_cast<size_t>(tracks.num_frames) * tracks.num_points;
  summary->frames = tracks.num_frames;
  summary->points = tracks.num_points;
  summary->cameras = tracks.camera_names;
  summary->visible_fraction_per_camera.clear();
  for (size_t c = 0; c < tracks.camera_names.size(); ++c) {
    int64_t seen = 0;
    const uint8_t* in_camera = tracks.camera_visibility(c);
    for (size_t i = 0; i < pairs; ++i) seen += in_camera[i];
    summary->visible_fraction_per_camera.push_back(pairs > 0 ? static_cast<double>(seen) / pairs : 0);
  }
  int64_t visible = 0;
  for (uint8_t v : tracks.visible) visible += v;
  summary->visible_fraction = pairs > 0 ? static_cast<double>(visible) / pairs : 0;
  summary->background_drift_m = 0;
  int background = 0;
  for (int i = 0; i < tracks.num_points; ++i) {
    const PointLabel label = static_cast<PointLabel>(tracks.label[i]);
    if (label == PointLabel::kRobot || label == PointLabel::kObject) continue;
    summary->background_drift_m +=
        (tracks.point(tracks.num_frames - 1, i) - tracks.point(tracks.query_frame[i], i)).cast<double>().norm();
    ++background;
  }
  if (background > 0) summary->background_drift_m /= background;
}

}  // namespace

TrackerResult RunTrack(const TrackerInput& input, const TrackerOptions& options, Progress* progress) {
  const Episode& episode = input.episode;
  const Tracks* queries = input.queries;
  options.Check();
  const int num_frames = episode.num_frames();
  if (queries != nullptr) {
    queries->Check("queries");
    if (queries->num_points == 0) throw InputError("queries", "points", "at least one query point", "none");
  }
  if (queries != nullptr && queries->num_frames != num_frames) {
    throw InputError("queries", "frames", std::to_string(num_frames) + " frames like the episode",
                     std::to_string(queries->num_frames));
  }
  for (int f : options.query_frames) {
    if (f >= num_frames) {
      throw InputError("TrackerOptions.query_frames = " + std::to_string(f) + " (the episode has " +
                       std::to_string(num_frames) + " frames)");
    }
  }
  // The points of each query frame, in their final order.
  std::map<int, std::vector<int>> by_frame;
  if (queries != nullptr) {
    for (int n = 0; n < queries->num_points; ++n) by_frame[queries->query_frame[n]].push_back(n);
  } else {
    const int k = static_cast<int>(options.query_frames.size());
    int next = 0;
    for (int j = 0; j < k; ++j) {
      const int count = options.num_points / k + (j < options.num_points % k ? 1 : 0);
      for (int i = 0; i < count; ++i) by_frame[options.query_frames[j]].push_back(next++);
    }
  }
  tracker::EpisodeContext context;
  for (const RigCamera& camera : episode.rig.cameras) context.rays.push_back(RayTable::Compute(camera.intrinsics));
  context.mask_values = tracker::ReadMaskValues(episode);
  TrackerResult result;
  std::vector<std::pair<std::vector<int>, Tracks>> groups;
  for (const auto& [frame, indices] : by_frame) {
    if (indices.empty()) continue;
    const Tracks subset = queries != nullptr ? SelectPoints(*queries, indices) : Tracks{};
    TrackerResult group = tracker::FrameTracker(episode, options, context, frame, input.robot)
                              .Run(static_cast<int>(indices.size()), queries != nullptr ? &subset : nullptr, progress);
    MergeCounts(group.summary, &result.summary);
    result.summary.query_frames.push_back(frame);
    groups.emplace_back(indices, std::move(group.tracks));
  }
  Tracks& merged = result.tracks;
  if (groups.size() == 1 && groups.front().second.num_points == static_cast<int>(groups.front().first.size()) &&
      std::is_sorted(groups.front().first.begin(), groups.front().first.end()) &&
      (groups.front().first.empty() || groups.front().first.back() + 1 == static_cast<int>(groups.front().first.size()))) {
    // One query frame with points 0 … N-1 in order: its tracks are the result (no second copy of [T, N] arrays).
    merged = std::move(groups.front().second);
    merged.frame_numbers = episode.frames;
    merged.timestamps_s = episode.timestamps_s;
    const size_t cameras = merged.camera_names.size(), pairs = static_cast<size_t>(num_frames) * merged.num_points;
    for (size_t i = 0; i < pairs; ++i) {
      uint8_t any = 0;
      for (size_t c = 0; c < cameras; ++c) any |= merged.camera_visibility(static_cast<int>(c))[i];
      merged.visible[i] = any;
    }
    SummariseTracks(merged, &result.summary);
    return result;
  }
  // Merge: every group's points back in their place (sampled groups may come out smaller than asked).
  int total = 0;
  for (const auto& [indices, tracks] : groups) total += tracks.num_points;
  merged = Tracks::Zeros(num_frames, total);
  merged.camera_names = groups.front().second.camera_names;
  merged.frame_numbers = episode.frames;
  merged.timestamps_s = episode.timestamps_s;
  const size_t cameras = merged.camera_names.size();
  merged.visible_per_camera.assign(cameras * num_frames * total, 0);
  int offset = 0;
  for (const auto& [indices, tracks] : groups) {
    for (int j = 0; j < tracks.num_points; ++j) {
      const int to = queries != nullptr ? indices[j] : offset + j;
      merged.label[to] = tracks.label[j];
      merged.query_frame[to] = tracks.query_frame[j];
      for (int t = 0; t < num_frames; ++t) {
        merged.point(t, to) = tracks.point(t, j);
        uint8_t any = 0;
        for (size_t c = 0; c < cameras; ++c) {
          const uint8_t seen = tracks.visible_in(c, t, j);
          merged.visible_in(c, t, to) = seen;
          any |= seen;
        }
        merged.visible[static_cast<size_t>(t) * total + to] = any;
      }
    }
    offset += tracks.num_points;
  }
  SummariseTracks(merged, &result.summary);
  return result;
}

}  // namespace p4d
