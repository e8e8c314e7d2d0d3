// Training windows over tracks files and their episodes: what the Pri4R point-track head is trained on.
//
// For an episode with T frames and a tracks file over the same frames, window t (0 <= t < T) holds
//  - P_t: the positions at frame t of a fixed subset of N_p track identities (chosen once per episode with the
//    seed; see SelectTrackIds for N < N_p),
//  - the displacement targets ΔP_τ = P_{τ+1} − P_τ for τ = t … t+H−1, aligned with the action chunk a_{t:t+H}:
//    action a_τ is the one commanded at frame τ and ΔP_τ is the motion from frame τ to frame τ+1 it produces,
//    so horizon step k pairs a_{t+k} with ΔP_{t+k},
//  - a target mask: step τ counts for point n when τ+1 < T and, unless hidden points count (HiddenPoints), the
//    point is visible at both τ and τ+1 (tracks always hold a position estimate for hidden points; ground truth
//    from the simulator holds the exact position, a tracker's estimate may be poor — hence the option),
//  - the observation at frame t: each observation camera's colour image resized to image_width × image_height,
//    and the proprioception row of frame t (episode proprio.csv; none when the episode has no such file),
//  - the action chunk a_t … a_{t+H−1} from the episode's actions.csv, with steps past the episode end padded by
//    repeating the last action and masked out (LeRobot's `action_is_pad`).
//
// Everything an episode contributes (selected tracks, resized images, proprio, actions) is loaded once and held
// in memory: about T × C × 3 × w × h bytes of images plus T × N_p × 4 × 4 bytes of tracks per episode.
//
// Windows are a plain function of the files and the options, and the Python reader (python/p4d_tracks) yields
// the same track windows bit for bit (tests/train_test.sh).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"

namespace p4d {

// Which tracks a window holds: kAll; kRobot (label robot only); kScene (every label but robot: objects, background,
// unknown) — the paper's robot-only and scene-only ablations.
enum class PointSet { kAll, kRobot, kScene };
inline std::vector<Choice<PointSet>> PointSetChoices() {
  return {{"all", PointSet::kAll}, {"robot", PointSet::kRobot}, {"scene", PointSet::kScene}};
}

// kSteps: per-step displacements ΔP_τ; kGoal: only the terminal displacement P_{min(t+H, T−1)} − P_t, held in the
// last horizon slot (the other slots are masked) — the paper's goal-only ablation.
enum class DisplacementTarget { kSteps, kGoal };
inline std::vector<Choice<DisplacementTarget>> DisplacementTargetChoices() {
  return {{"steps", DisplacementTarget::kSteps}, {"goal", DisplacementTarget::kGoal}};
}

// Whether displacements of hidden points count: kAuto counts them when the tracks file says hidden positions are
// exact (simulation and synthetic ground truth, TracksMetadata::hidden_positions_exact) and masks them otherwise (a
// tracker's estimate of a hidden point may be poor); kCount and kMask decide for every file.
enum class HiddenPoints { kAuto, kCount, kMask };
inline std::vector<Choice<HiddenPoints>> HiddenPointsChoices() {
  return {{"auto", HiddenPoints::kAuto}, {"count", HiddenPoints::kCount}, {"mask", HiddenPoints::kMask}};
}

struct WindowOptions {
  int num_points = 256;   // N_p, track identities per episode
  int horizon = 8;        // H, steps of the action chunk and of the displacement targets
  uint64_t seed = 0;      // seed of the track subset
  PointSet point_set = PointSet::kAll;
  DisplacementTarget target = DisplacementTarget::kSteps;
  // Non-empty: 2D tracks projected into this camera of the episode rig (the paper's 2D ablation). Points and
  // displacements are then pixels divided by max(width, height); a point counts where it is visible and projects
  // inside the image (with per-camera visibility when the tracks file has it).
  std::string track_2d_camera;
  HiddenPoints hidden_points = HiddenPoints::kAuto;  // whether displacements of hidden points count (see above)
  std::vector<std::string> cameras;  // observation cameras, empty = all cameras of the first episode's rig
  int image_width = 64;              // observation image size after resizing (area interpolation)
  int image_height = 48;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  // Throws InputError "WindowOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
  int point_dim() const { return track_2d_camera.empty() ? 3 : 2; }
};

template <typename Visit>
void WindowOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"num_points", &num_points, "N_p: track identities per episode, [1, 100000]", Between(1, 100000)});
  visit(Field<int>{"horizon", &horizon, "H: steps of the action chunk and the displacement targets, [1, 1000]",
                   Between(1, 1000)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the track subset"});
  visit(EnumField<PointSet>{"point_set", &point_set,
                            "Tracks used: all, robot (label robot) or scene (every label but robot)",
                            PointSetChoices()});
  visit(EnumField<DisplacementTarget>{"target", &target,
                                      "steps (per-step displacements) or goal (terminal displacement only)",
                                      DisplacementTargetChoices()});
  visit(Field<std::string>{"track_2d_camera", &track_2d_camera, "2D tracks projected into this camera (ablation)"});
  visit(EnumField<HiddenPoints>{"hidden_points", &hidden_points,
                                "Displacements of hidden points: auto (counted when the tracks file says its hidden "
                                "positions are exact: simulation ground truth), count or mask",
                                HiddenPointsChoices()});
  visit(Field<std::vector<std::string>>{"cameras", &cameras,
                                        "Observation cameras (default: all of the first episode)"});
  visit(Field<int>{"image_width", &image_width, "Observation image width after resizing, pixels, [8, 1024]",
                   Between(8, 1024)});
  visit(Field<int>{"image_height", &image_height, "Observation image height after resizing, pixels, [8, 1024]",
                   Between(8, 1024)});
}

// One episode and its tracks file. `tracks` empty = <episode>/tracks.h5.
struct WindowSource {
  std::string episode;
  std::string tracks;
};

struct EpisodeWindows {
  std::string episode;  // folder
  std::string tracks;   // tracks file
  int num_frames = 0;   // T
  std::vector<int64_t> frame_numbers;  // [T] episode frame numbers
  std::vector<int32_t> track_ids;      // [N_p] selected track identities (indices into the tracks file)
  int num_distinct_tracks = 0;         // distinct identities among track_ids (< N_p when the file had fewer)
  bool hidden_points_counted = false;  // the HiddenPoints rule's answer for this file
  std::vector<float> points;           // [T, N_p, D] selected tracks (world metres, or normalised pixels in 2D)
  std::vector<uint8_t> usable;         // [T, N_p] 1 where the point's position counts (visibility rule above)
  std::vector<uint8_t> labels;         // [N_p] PointLabel codes
  std::vector<uint8_t> images;         // [T, C, 3, h, w] RGB
  std::vector<float> proprio;          // [T, P]
  std::vector<float> actions;          // [T, A]
};

struct Window {
  int episode = 0;          // index into WindowDataset::episodes()
  int frame_index = 0;      // t
  int64_t frame_number = 0;
  std::vector<float> points;       // [N_p, D] P_t
  std::vector<float> targets;      // [H, N_p, D] ΔP (0 where masked)
  std::vector<float> target_mask;  // [H, N_p] 1 = counts
  std::vector<uint8_t> images;     // [C, 3, h, w]
  std::vector<float> proprio;      // [P]
  std::vector<float> actions;      // [H, A] (padded steps repeat the last action)
  std::vector<float> action_mask;  // [H] 1 = a real action, 0 = padding
};

class WindowDataset {
 public:
  // Loads every source. Throws InputError naming the file and field for: a missing or unreadable tracks file,
  // NaN or Inf in the tracks (naming the episode and frame), a tracks file whose frame count or frame numbers do
  // not match its episode, a tracks file with fewer than H + 1 frames, a missing or malformed actions.csv (rows
  // must cover every frame), proprio or action widths that differ between episodes, an observation or 2D camera
  // missing from a rig, no track left after the point-set filter.
  static WindowDataset Load(const std::vector<WindowSource>& sources, const WindowOptions& options,
                            Progress* progress);

  const WindowOptions& options() const { return options_; }
  const std::vector<EpisodeWindows>& episodes() const { return episodes_; }
  int size() const { return static_cast<int>(index_.size()); }  // windows over all episodes
  int num_cameras() const { return static_cast<int>(options_.cameras.size()); }
  int proprio_dim() const { return proprio_dim_; }
  int action_dim() const { return action_dim_; }
  // Fills window i (episode-major, then t).
  void Get(int i, Window* window) const;

 private:
  WindowOptions options_;
  std::vector<EpisodeWindows> episodes_;
  std::vector<std::pair<int, int>> index_;  // (episode, t)
  int proprio_dim_ = 0;
  int action_dim_ = 0;
};

// Writes windows `indices` of `dataset` (track arrays, actions and proprio; no images) as HDF5 for inspection and
// for checking other readers (the Python package) against: per window W, datasets episode [W] (index into
// the root attribute episode_paths, one path per line), frame_index [W], frame_number [W], track_ids [W, N_p], points
// [W, N_p, D], targets [W, H, N_p, D], target_mask [W, H, N_p], actions [W, H, A], action_mask [W, H],
// proprio [W, P]. Atomic. Throws InputError for an index out of range.
void WriteWindows(const WindowDataset& dataset, const std::vector<int>& indices, const std::string& path);

// The N_p track identities used for an episode, from the candidates (ascending track indices that pass the point
// set filter): with n ≥ N_p candidates, a partial Fisher–Yates shuffle with SplitMix64(seed) — swap position i with
// i + Next() mod (n − i) for i < N_p — and the first N_p sorted ascending; with n < N_p, all n, then N_p − n more
// drawn as candidates[Next() mod n] (repeats, so that batches keep a fixed shape; a repeated track weighs more in
// the loss). The Python reader implements the same.
std::vector<int32_t> SelectTrackIds(const std::vector<int32_t>& candidates, int num_points, uint64_t seed);

// A per-frame table of an episode (actions.csv, proprio.csv): '#' comments, rows "frame, v_0, …, v_{D−1}", one
// per episode frame (any order). Returns [T, D] in frame order of `frame_numbers`. Throws InputError naming the
// file and line for rows of different widths, unknown or repeated frames, and frames without a row.
std::vector<float> ReadFrameTable(const std::string& path, const std::vector<int64_t>& frame_numbers, int* width);

}  // namespace p4d
