#include "tracks/tracker/frame_tracker.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <opencv2/video/tracking.hpp>

#include "core/random.h"
#include "geometry/read_ahead.h"
#include "tracks/tracker/follow.h"
#include "tracks/tracker/neighbour_graph.h"

namespace p4d::tracker {
namespace {

constexpr double kJoinDistance_m = 0.1;  // a query hidden at the query frame joins the nearest part within this
// Lucas-Kanade's termination: at most this many iterations, or a step below kLkEpsilonPx.
constexpr int kLkIterations = 30;
constexpr double kLkEpsilonPx = 0.01;
const cv::Point2f kNoPixel(-1e6f, -1e6f);  // a flow result that does not exist
constexpr float kNoPixelBelow = -1e5f;     // ... recognised by x below this
// Parts: a posed model agreeing with fewer predicted pixels, or with less than kMinAgreement of them, is lost.
constexpr int kMinPredictedAgreement = 10;
constexpr double kMinAgreement = 0.5;
constexpr int kMinRelocaliseData = 20;   // data points a lost part needs to be re-found
constexpr int kIcpIterations = 20;       // re-finding: ICP rounds
// A re-found candidate replaces the pose when it agrees with more than kBetterFactor x as many pixels, plus
// kBetterMargin.
constexpr double kBetterFactor = 1.1;
constexpr int kBetterMargin = 5;
constexpr uint64_t kModelSeedMix = 0x9e3779b97f4a7c15ULL;  // the parts' model subsets: seed ^ this
constexpr uint64_t kDataSeedStep = 0x51ed27ULL;            // a lost part's data subset: seed + this x (frame + 1) ...
constexpr uint64_t kPartSeedStep = 0x9e37ULL;              // ... + this x part
constexpr size_t kMinRigidityNeighbours = 4;  // the local-rigidity check needs this many seen neighbours
constexpr double kFlowSigmaPx = 0.5;          // a flow result's error across the ray (besides the poses'), pixels
// follow_motion (follow.h): a point's depth may change along its camera's ray by at most kFollowMaxStep_m per frame
// (3 m/s at 30 fps); the neighbours' motion is fitted with inliers within kFollowInlier_m (or 3 medians); a point's
// candidate neighbours are the nearest kFollowCandidates x follow_neighbours of its class.
constexpr double kFollowMaxStep_m = 0.1;
constexpr double kFollowInlier_m = 0.01;
constexpr int kFollowCandidates = 4;
constexpr int kFollowClassCodes = 8;  // class codes (2 x label + foreground) below this, per segment

}  // namespace

FrameTracker::FrameTracker(const Episode& episode, const TrackerOptions& options, const EpisodeContext& context,
                           int query_frame, PosedBodies* robot)
    : episode_(episode),
      options_(options),
      context_(context),
      query_frame_(query_frame),
      robot_(robot),
      num_cameras_(episode.num_cameras()),
      num_frames_(episode.num_frames()) {
  for (int c = 0; c < num_cameras_; ++c) have_masks_ = have_masks_ && episode.has_masks(c);
  follow_ = options.follow_motion == FollowMode::kOn || (options.follow_motion == FollowMode::kAuto && !have_masks_);
  filter_noise_.acceleration_m = options.point_acceleration_m;
}

std::vector<RegistrationView> FrameTracker::Cameras(const std::vector<View>& frame_views) const {
  std::vector<RegistrationView> r;
  for (int c = 0; c < num_cameras_; ++c) {
    r.push_back({&frame_views[c], &episode_.rig.cameras[c].intrinsics, &context_.rays[c]});
  }
  return r;
}

uint8_t& FrameTracker::Visible(int c, int t, int i) { return result_.tracks.visible_in(c, t, i); }

Vec3 FrameTracker::NormalOf(int i) const {
  return part_of_[i] >= 0 ? Vec3(parts_[part_of_[i]].pose.linear() * query_normal_[i]) : query_normal_[i];
}

// The query frame's views, the depth margin (with the noise given or estimated), the queries and their graph.
void FrameTracker::SetUpQueries(int num_points, const Tracks* queries) {
  given_queries_ = queries != nullptr;
  views_.resize(num_cameras_);
  for (int c = 0; c < num_cameras_; ++c) views_[c] = LoadView(episode_, c, query_frame_);
  DepthNoise noise{std::max(options_.depth_noise_floor_m, 0.0), options_.depth_noise_at_1m_m};
  if (options_.depth_noise_at_1m_m < 0) {
    noise = EstimateDepthNoise(episode_, views_, context_.rays, query_frame_, follow_);
    if (options_.depth_noise_floor_m >= 0) noise.floor_m = options_.depth_noise_floor_m;
  }
  margin_ = {options_.depth_margin_m, options_.depth_margin_rel, noise};
  queries_ = queries != nullptr
                 ? GivenQueries(*queries, query_frame_)
                 : SampleQueries(episode_, views_, options_, context_.mask_values, query_frame_, num_points);
  const int n = queries_.size();
  // Neighbours among the query points of the same class (Delaunay graph).
  std::vector<int> group(n);
  for (int i = 0; i < n; ++i) group[i] = 2 * queries_.label[i] + (queries_.foreground[i] ? 1 : 0);
  neighbours_ = DelaunayNeighbours(queries_.point, group, options_.neighbours, options_.max_neighbour_distance_m);
}

// The result's arrays, before the segments of given queries are known.
void FrameTracker::StartTracks() {
  const int n = queries_.size();
  Tracks& tracks = result_.tracks;
  tracks = Tracks::Zeros(num_frames_, n);
  for (int i = 0; i < n; ++i) {
    tracks.label[i] = queries_.label[i];
    tracks.query_frame[i] = query_frame_;
    result_.summary.foreground_points += queries_.foreground[i] ? 1 : 0;
  }
  for (const RigCamera& camera : episode_.rig.cameras) tracks.camera_names.push_back(camera.name);
  tracks.visible_per_camera.assign(static_cast<size_t>(num_cameras_) * num_frames_ * n, 0);
  tracks.frame_numbers = episode_.frames;
  tracks.timestamps_s = episode_.timestamps_s;
}

// Rigid parts: the foreground queries of one mask value (unless masks.yaml calls it not rigid).
void FrameTracker::GroupParts() {
  std::map<int, int> index_of_value;
  for (int i = 0; i < queries_.size(); ++i) {
    const int segment = queries_.segment[i];
    if (held_static_[i] || segment <= 0) continue;
    const auto named = context_.mask_values.find(segment);
    if (named != context_.mask_values.end() && !named->second.rigid) continue;  // tracked alone
    auto [it, inserted] = index_of_value.emplace(segment, static_cast<int>(parts_.size()));
    if (inserted) {
      parts_.emplace_back();
      parts_.back().mask_value = segment;
    }
    parts_[it->second].members.push_back(i);
    part_of_[i] = it->second;
  }
}

// Foreground queries without a segment (hidden in every camera at the query frame) move with the part of the
// nearest query of the same label within kJoinDistance_m; their visibility is not tied to a mask value.
void FrameTracker::JoinHiddenQueries() {
  const int n = queries_.size();
  std::vector<int> joined(n, -1);
  for (int i = 0; i < n; ++i) {
    if (held_static_[i] || !queries_.foreground[i] || part_of_[i] >= 0 || queries_.segment[i] > 0) continue;
    double nearest = kJoinDistance_m * kJoinDistance_m;
    for (int j = 0; j < n; ++j) {
      const double d = (queries_.point[j] - queries_.point[i]).squaredNorm();
      if (part_of_[j] >= 0 && queries_.label[j] == queries_.label[i] && d < nearest) {
        nearest = d;
        joined[i] = part_of_[j];
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (joined[i] < 0) continue;
    part_of_[i] = joined[i];
    parts_[joined[i]].members.push_back(i);
    ++result_.summary.joined_parts;
  }
}

// Robot parts posed by forward kinematics: the mask value's body (masks.yaml) is a body the robot poses.
void FrameTracker::PoseKinematicParts() {
  kinematics_ = parts_.empty() ? nullptr : robot_;
  if (kinematics_ == nullptr) return;
  for (Part& part : parts_) {
    const auto it = context_.mask_values.find(part.mask_value);
    const bool named_robot =
        it != context_.mask_values.end() && it->second.label == PointLabel::kRobot && !it->second.body.empty();
    part.body = named_robot ? kinematics_->FindPosedBody(it->second.body) : -1;
    kinematic_bodies_.push_back(part.body);
    result_.summary.kinematic_parts += part.body >= 0;
  }
  std::vector<int> posed;
  for (int body : kinematic_bodies_) posed.push_back(std::max(body, 0));
  const std::vector<Eigen::Isometry3d> at_query = kinematics_->Poses(episode_.frames[query_frame_], posed);
  for (size_t p = 0; p < parts_.size(); ++p) parts_[p].body_at_query = at_query[p];
}

void FrameTracker::BuildModels() {
  if (parts_.empty() || options_.surface_points <= 0) return;
  std::set<int> values;
  for (const Part& part : parts_) values.insert(part.mask_value);
  Random model_random{options_.seed ^ kModelSeedMix};
  std::map<int, PartModel> models = BuildPartModels(Cameras(views_), values, options_.edge_jump_rel,
                                                    margin_.noise, options_.surface_points, &model_random);
  for (Part& part : parts_) part.model = std::move(models[part.mask_value]);
}

// Normals, visibility at the query frame, the tracks' query-frame points, and the query-frame templates: each
// camera's query image and the query's pixel in it, where it was visible.
void FrameTracker::StartVisibilityAndTemplates() {
  const int n = queries_.size();
  const std::vector<RegistrationView> cameras = Cameras(views_);
  query_normal_.assign(n, Vec3::Zero());
  for (int i = 0; i < n; ++i) {
    query_normal_[i] = QueryNormal(cameras, queries_.point[i], margin_, options_.edge_jump_rel);
  }
  position_ = queries_.point;
  filters_ = std::vector<PointFilter>(position_.begin(), position_.end());
  for (int c = 0; c < num_cameras_; ++c) {
    for (int i = 0; i < n; ++i) {
      Visible(c, query_frame_, i) =
          VisibleIn(cameras[c], position_[i], query_normal_[i], queries_.segment[i], margin_,
                    options_.edge_jump_rel) != 0;
    }
  }
  for (int i = 0; i < n; ++i) result_.tracks.point(query_frame_, i) = position_[i].cast<float>();
  template_image_.resize(num_cameras_);
  template_pixel_.assign(num_cameras_, std::vector<cv::Point2f>(n));
  for (int c = 0; c < num_cameras_; ++c) {
    template_image_[c] = views_[c].grey;
    const CameraIntrinsics& k = episode_.rig.cameras[c].intrinsics;
    for (int i = 0; i < n; ++i) {
      if (!Visible(c, query_frame_, i)) {
        template_pixel_[c][i] = cv::Point2f(-1, -1);
        continue;
      }
      const Eigen::Vector2d px = k.Project(views_[c].camera_from_world * queries_.point[i]);
      template_pixel_[c][i] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
    }
  }
  StartKeyframes();
}

void FrameTracker::StartKeyframes() {
  pixel_ = template_pixel_;
  keyframe_pixel_ = template_pixel_;
  keyframe_image_ = template_image_;
  keyframe_frame_.assign(num_cameras_, query_frame_);
}

TrackerResult FrameTracker::Run(int num_points, const Tracks* queries, Progress* progress) {
  // Every camera's frames in the order the passes below read them (the query frame, forward, then backward),
  // decoded ahead on a thread of their own (geometry/read_ahead.h).
  std::vector<FrameRead> order;
  auto read = [&](int t) {
    for (int c = 0; c < num_cameras_; ++c) order.push_back({c, t, /*depth=*/true, /*color=*/true, /*mask=*/true});
  };
  for (int t = query_frame_; t < num_frames_; ++t) read(t);
  for (int t = query_frame_ - 1; t >= 0; --t) read(t);
  const FrameReadAhead read_ahead(episode_, std::move(order));
  SetUpQueries(num_points, queries);
  StartTracks();
  if (given_queries_ && have_masks_) AssignSegments(Cameras(views_), margin_, options_.edge_jump_rel, &queries_);
  const int n = queries_.size();
  // Background queries (outside the foreground masks, or labelled background) are the static scene: they keep
  // their world position — also when a camera moves, its per-frame pose is known — and only their visibility is
  // decided, frame by frame.
  held_static_.assign(n, false);
  for (int i = 0; i < n; ++i) {
    held_static_[i] = options_.static_background && (have_masks_ || given_queries_) && !queries_.foreground[i];
  }
  part_of_.assign(n, -1);
  const bool use_parts = have_masks_ && (options_.parts == PartsMode::kMasks ||
                                         (options_.parts == PartsMode::kAuto && !episode_.masks_yaml.empty()));
  if (use_parts) {
    GroupParts();
    JoinHiddenQueries();
  }
  result_.summary.parts = static_cast<int>(parts_.size());
  PoseKinematicParts();
  result_.summary.depth_noise_at_1m_m = margin_.noise.at_1m_m;
  result_.summary.depth_noise_floor_m = margin_.noise.floor_m;
  BuildModels();
  StartVisibilityAndTemplates();
  if (follow_) StartFollowing();

  ProgressStart(progress, query_frame_ == 0 ? std::string("track") : "track from frame " + std::to_string(query_frame_),
                num_frames_ - 1);
  std::vector<View> current = views_;
  for (int t = query_frame_; t + 1 < num_frames_; ++t) {
    Step(t, t + 1, &current);
    ProgressAdvance(progress);
  }
  position_ = queries_.point;
  StartKeyframes();
  filters_ = std::vector<PointFilter>(position_.begin(), position_.end());
  for (Part& part : parts_) part.pose = part.previous = Eigen::Isometry3d::Identity();
  current = std::move(views_);
  for (int t = query_frame_; t > 0; --t) {
    Step(t, t - 1, &current);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  return std::move(result_);
}

void FrameTracker::Step(int t, int next, std::vector<View>* current) {
  std::vector<View> upcoming(num_cameras_);
  for (int c = 0; c < num_cameras_; ++c) upcoming[c] = LoadView(episode_, c, next);
  // Constant-velocity predictions: of each part's pose, and of every point.
  std::vector<Eigen::Isometry3d> guess(parts_.size());
  for (size_t p = 0; p < parts_.size(); ++p) guess[p] = parts_[p].pose * parts_[p].previous.inverse() * parts_[p].pose;
  for (int i = 0; i < queries_.size(); ++i) {
    if (!held_static_[i] && part_of_[i] < 0 && !Followed(i)) filters_[i].Predict(filter_noise_);
  }
  const std::vector<Vec3> predicted = PredictPoints(guess);
  Observations observed(queries_.size());
  for (int c = 0; c < num_cameras_; ++c) {
    FlowCamera(c, t, (*current)[c], upcoming[c], predicted, &observed);
    UpdateKeyframe(c, next, upcoming[c]);
  }
  if (follow_) FollowPointsAlone(t, *current, upcoming);
  FitParts(next, upcoming, guess, observed);
  UpdatePoints(observed);
  UpdateVisibility(t, next, upcoming);
  *current = std::move(upcoming);
}

std::vector<Vec3> FrameTracker::PredictPoints(const std::vector<Eigen::Isometry3d>& guess) const {
  std::vector<Vec3> predicted(queries_.size());
  for (int i = 0; i < queries_.size(); ++i) {
    if (held_static_[i]) {
      predicted[i] = position_[i];
    } else if (part_of_[i] >= 0) {
      predicted[i] = guess[part_of_[i]] * queries_.point[i];
    } else {
      predicted[i] = filters_[i].position();
    }
  }
  return predicted;
}

// One flow result: lifted if it lands inside, on depth consistent with the prediction and on the point's own
// segment.
bool FrameTracker::Observe(int i, const View& view, const CameraIntrinsics& k, const std::vector<Vec3>& predicted,
                           const cv::Point2f& to, Observations* observed) {
  TrackerSummary& summary = result_.summary;
  const int u = static_cast<int>(std::lround(to.x)), v = static_cast<int>(std::lround(to.y));
  if (!view.inside(u, v)) {
    ++summary.flow_rejected;
    return false;
  }
  const double expected = (view.camera_from_world * predicted[i]).z();
  const double depth = DepthNear(view, u, v, expected, options_.edge_jump_rel, nullptr);
  // A part's point is judged against a prediction that may be centimetres off when the part accelerates: its depth
  // only has to be near (the mask check below and the robust fit do the rest).
  const int segment = queries_.segment[i];
  const double margin = part_of_[i] >= 0 && segment > 0
                            ? std::max(margin_.At(expected), options_.part_depth_gate_m)
                            : margin_.At(expected);
  if (depth <= 0 || depth < expected - margin) {
    ++summary.occluded;
    return false;
  }
  if (depth > expected + margin) {
    ++summary.slipped;
    return false;
  }
  const int m = MaskAt(view, to.x, to.y);
  if (segment >= 0 && m >= 0 && m != segment) {
    ++summary.off_segment;
    return false;
  }
  // A point tracked alone that did not move in the world — its flow result lands within still_px of where its
  // current position projects in the upcoming view (and its depth agrees) — keeps its position: re-lifting it every
  // frame would random-walk it along surfaces by the flow's sub-pixel error and the depth noise.
  if (part_of_[i] < 0) {
    const Vec3 still = view.camera_from_world * position_[i];
    const Eigen::Vector2d still_px = still.z() > 0 ? k.Project(still) : Eigen::Vector2d(-1e9, -1e9);
    // Within the poses' noise (3 sigma of the floor, in pixels at the point's depth) a point has not moved either.
    const double still_limit_px = std::max(options_.still_px, kNoiseSigmas * margin_.noise.floor_m * k.fx / depth);
    if (std::hypot(to.x - still_px.x(), to.y - still_px.y()) < still_limit_px) {
      (*observed)[i].push_back({position_[i], Vec3::UnitZ(), 0, 0});
      return true;
    }
  }
  Vec3 ray;
  if (!k.PixelToRay(Eigen::Vector2d(to.x, to.y), &ray)) return false;
  // Noise: the depth's along the ray; across it the flow's error and the poses' (the noise floor).
  const double across = std::hypot(margin_.noise.floor_m, kFlowSigmaPx * depth / k.fx);
  (*observed)[i].push_back({view.world_from_camera * (depth * ray), view.world_from_camera.linear() * ray,
                            margin_.Noise(depth), across});
  return true;
}

// Frame-to-frame flow of camera c's visible points from a constant-velocity prediction, with a forward-backward
// check started from the same prediction; then the same points matched against their query-frame appearance.
void FrameTracker::FlowCamera(int c, int t, const View& current, const View& view, const std::vector<Vec3>& predicted,
                              Observations* observed) {
  const CameraIntrinsics& k = episode_.rig.cameras[c].intrinsics;
  const int n = queries_.size();
  // Per group (points of parts, points alone: each with its LK window): the queries flowed, from where, and guesses.
  std::vector<cv::Point2f> from[2], guess[2];
  std::vector<int> which[2];
  // A part's pose needs only some of its points: at most flow_points_per_part of them per camera are flowed (in
  // query order, which is farthest-point order for sampled queries, so spread over the part).
  std::vector<int> flowed(parts_.size(), 0);
  for (int i = 0; i < n; ++i) {
    if (!Visible(c, t, i) || held_static_[i]) continue;
    if (part_of_[i] >= 0 && parts_[part_of_[i]].body >= 0) continue;  // posed by kinematics
    if (part_of_[i] < 0 && follow_) continue;  // FollowPointsAlone
    if (part_of_[i] >= 0 && options_.flow_points_per_part > 0 &&
        flowed[part_of_[i]]++ >= options_.flow_points_per_part) {
      continue;
    }
    const Vec3 p = current.camera_from_world * position_[i];
    const Vec3 ahead = view.camera_from_world * predicted[i];
    if (p.z() <= 0 || ahead.z() <= 0) continue;
    Eigen::Vector2d px = k.Project(p);
    const Eigen::Vector2d guess_px = k.Project(ahead);
    if (part_of_[i] < 0 && pixel_[c][i].x > kNoPixelBelow) px = {pixel_[c][i].x, pixel_[c][i].y};
    const int g = part_of_[i] < 0 ? 1 : 0;
    from[g].emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
    guess[g].emplace_back(static_cast<float>(guess_px.x()), static_cast<float>(guess_px.y()));
    which[g].push_back(i);
  }
  const int windows[2] = {options_.lk_window_px, options_.point_lk_window_px};
  // Frame-to-frame flow; a part's results are observed at once (the template matches start where they landed).
  std::vector<cv::Point2f> tracked(n, kNoPixel), starts(n, kNoPixel);
  for (int g = 0; g < 2; ++g) {
    FlowPoints(current.grey, view.grey, from[g], guess[g], which[g], windows[g], &tracked);
    for (size_t j = 0; j < which[g].size(); ++j) {
      const int i = which[g][j];
      if (g == 0 && tracked[i].x > kNoPixelBelow && !Observe(i, view, k, predicted, tracked[i], observed)) {
        tracked[i] = kNoPixel;
      }
      starts[i] = tracked[i].x > kNoPixelBelow ? tracked[i] : guess[g][j];
    }
  }
  // Drift control: the same points matched against their query-frame appearance and, for points alone, against
  // their appearance at the camera's last keyframe (a shorter baseline, so a similar view), starting from where
  // the flow put them; a match may move the point by at most max_template_shift_px — a correction of drift, not a
  // jump to another period of a repetitive texture.
  const bool templates = options_.templates && t != query_frame_;
  const bool keyframe = templates && keyframe_frame_[c] != query_frame_;
  std::vector<cv::Point2f> query_match(n, kNoPixel), keyframe_match(n, kNoPixel);
  for (int g = 0; g < 2 && templates; ++g) {
    MatchTemplates(template_image_[c], template_pixel_[c], view.grey, which[g], starts, windows[g], &query_match);
    if (g == 1 && keyframe) {
      MatchTemplates(keyframe_image_[c], keyframe_pixel_[c], view.grey, which[g], starts, windows[g],
                     &keyframe_match);
    }
  }
  for (int i : which[0]) {
    if (query_match[i].x > kNoPixelBelow) Observe(i, view, k, predicted, query_match[i], observed);
  }
  for (int i : which[1]) {
    // A point alone: one observation per camera, from the best of its image positions.
    pixel_[c][i] = kNoPixel;
    for (const cv::Point2f& candidate : {query_match[i], keyframe_match[i], tracked[i]}) {
      if (candidate.x > kNoPixelBelow && Observe(i, view, k, predicted, candidate, observed)) {
        pixel_[c][i] = candidate;
        break;
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (part_of_[i] < 0 && !follow_ && !Visible(c, t, i)) pixel_[c][i] = kNoPixel;
  }
}

void FrameTracker::FlowPoints(const cv::Mat& current, const cv::Mat& upcoming, const std::vector<cv::Point2f>& from,
                              const std::vector<cv::Point2f>& guess, const std::vector<int>& which, int window_px,
                              std::vector<cv::Point2f>* tracked) {
  if (from.empty()) return;
  const cv::Size window(window_px, window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kLkIterations, kLkEpsilonPx);
  std::vector<uchar> status, back_status;
  std::vector<float> error;
  std::vector<cv::Point2f> to = guess;
  cv::calcOpticalFlowPyrLK(current, upcoming, from, to, status, error, window, options_.lk_levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // The backward check starts from the same prediction, reversed: to minus the predicted motion.
  std::vector<cv::Point2f> back(to.size());
  for (size_t j = 0; j < to.size(); ++j) back[j] = to[j] - (guess[j] - from[j]);
  cv::calcOpticalFlowPyrLK(upcoming, current, to, back, back_status, error, window, options_.lk_levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t j = 0; j < which.size(); ++j) {
    const double fb = std::hypot(back[j].x - from[j].x, back[j].y - from[j].y);
    if (!status[j] || !back_status[j] || fb > options_.max_fb_error_px) {
      ++result_.summary.flow_rejected;
      continue;
    }
    (*tracked)[which[j]] = to[j];
  }
}

// follow_motion: each point alone's candidate neighbours, the others of its class (and segment, where known)
// nearest at the query frame.
void FrameTracker::StartFollowing() {
  const int n = queries_.size();
  std::vector<int> group(n, -1);
  for (int i = 0; i < n; ++i) {
    if (held_static_[i] || part_of_[i] >= 0) continue;
    const int code = 2 * queries_.label[i] + (queries_.foreground[i] ? 1 : 0);
    group[i] = (queries_.segment[i] + 1) * kFollowClassCodes + code;
  }
  follow_candidates_ = NearestInGroup(queries_.point, group, kFollowCandidates * options_.follow_neighbours);
  followed_ = position_;
  follow_residual_.assign(n, 0);
}

bool FrameTracker::Followed(int i) const { return follow_ && part_of_[i] < 0 && !held_static_[i]; }

void FrameTracker::FollowInCamera(int c, int t, const View& current, const View& upcoming, std::vector<Vec3>* sum,
                                  std::vector<int>* count, std::vector<cv::Point2f>* landed) {
  const CameraIntrinsics& k = episode_.rig.cameras[c].intrinsics;
  std::vector<int> which;
  std::vector<double> z_m;  // their depth in this camera now
  std::vector<cv::Point2f> from;
  for (int i = 0; i < queries_.size(); ++i) {
    if (!Followed(i) || !Visible(c, t, i)) continue;  // where hidden, its pixel shows something else
    const Vec3 p = current.camera_from_world * position_[i];
    if (p.z() <= 0) continue;
    // From where this camera's flow left it (sub-pixel, its own image), else from its position's projection.
    cv::Point2f start = pixel_[c][i];
    if (start.x < 0 || start.y < 0) {
      const Eigen::Vector2d px = k.Project(p);
      start = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
    }
    which.push_back(i);
    z_m.push_back(p.z());
    from.push_back(start);
  }
  if (which.empty()) return;  // no flow to compute
  const FollowFlow flow = ComputeFollowFlow(current.grey, upcoming.grey);
  std::vector<cv::Point2f> to;
  const std::vector<bool> landed_here = FollowPixels(flow, current.grey, upcoming.grey, from,
                                                     options_.follow_min_texture, options_.follow_fb_error_px,
                                                     options_.lk_levels, &to);
  for (size_t j = 0; j < which.size(); ++j) {
    if (!landed_here[j]) continue;
    const int i = which[j];
    // The depth where it lands, unless that straddles a depth edge (which side it is on is unknown).
    const int u = static_cast<int>(std::lround(to[j].x)), v = static_cast<int>(std::lround(to[j].y));
    bool on_edge = false;
    DepthNear(upcoming, u, v, 0, options_.edge_jump_rel, &on_edge);
    const double depth = upcoming.depth_m(u, v);
    Vec3 ray;
    if (on_edge || depth <= 0 || std::abs(depth - z_m[j]) > kFollowMaxStep_m ||
        !k.PixelToRay({to[j].x, to[j].y}, &ray)) {
      continue;
    }
    (*sum)[i] += upcoming.world_from_camera * (depth * ray);
    ++(*count)[i];
    (*landed)[i] = to[j];
  }
}

void FrameTracker::FollowPointsAlone(int t, const std::vector<View>& current, const std::vector<View>& upcoming) {
  const int n = queries_.size();
  std::vector<Vec3> sum(n, Vec3::Zero());
  std::vector<int> count(n, 0);
  std::vector<std::vector<cv::Point2f>> landed(num_cameras_, std::vector<cv::Point2f>(n, kNoPixel));
  for (int c = 0; c < num_cameras_; ++c) FollowInCamera(c, t, current[c], upcoming[c], &sum, &count, &landed[c]);
  std::vector<bool> observed(n, false);
  std::vector<Vec3> own = position_;
  for (int i = 0; i < n; ++i) {
    if (count[i] == 0) continue;
    own[i] = sum[i] / count[i];
    observed[i] = true;
  }
  followed_ = own;
  TrackerSummary& summary = result_.summary;
  for (int i = 0; i < n; ++i) {
    if (!Followed(i)) continue;
    Vec3 moved;
    follow_residual_[i] = 0;
    if (!NeighbourMotion(follow_candidates_[i], queries_.point, own, observed, options_.follow_neighbours,
                         kFollowInlier_m, options_.min_part_spread_m, queries_.point[i], &moved,
                         &follow_residual_[i])) {
      observed[i] ? ++summary.followed_observed : ++summary.unseen_held;
      continue;
    }
    if (observed[i] && (moved - own[i]).norm() <= options_.follow_rigidity_m) {
      follow_residual_[i] = 0;  // on its own depth
      ++summary.followed_observed;
      continue;
    }
    observed[i] ? ++summary.rigidity_corrected : ++summary.followed_by_neighbours;
    followed_[i] = moved;
    for (int c = 0; c < num_cameras_; ++c) landed[c][i] = kNoPixel;  // its image positions were wrong
  }
  for (int c = 0; c < num_cameras_; ++c) {
    for (int i = 0; i < n; ++i) {
      if (Followed(i)) pixel_[c][i] = landed[c][i];
    }
  }
}

void FrameTracker::MatchTemplates(const cv::Mat& image, const std::vector<cv::Point2f>& pixels,
                                  const cv::Mat& upcoming, const std::vector<int>& which,
                                  const std::vector<cv::Point2f>& starts, int window_px,
                                  std::vector<cv::Point2f>* matched) {
  std::vector<cv::Point2f> from, to;
  std::vector<int> matching;
  for (int i : which) {
    if (pixels[i].x < 0) continue;
    from.push_back(pixels[i]);
    to.push_back(starts[i]);
    matching.push_back(i);
  }
  if (from.empty()) return;
  const cv::Size window(window_px, window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kLkIterations, kLkEpsilonPx);
  std::vector<uchar> status;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(image, upcoming, from, to, status, error, window, options_.lk_levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  for (size_t j = 0; j < matching.size(); ++j) {
    const cv::Point2f& start = starts[matching[j]];
    if (!status[j] || error[j] > options_.max_template_error ||
        std::hypot(to[j].x - start.x, to[j].y - start.y) > options_.max_template_shift_px) {
      ++result_.summary.template_rejected;
      continue;
    }
    ++result_.summary.template_matched;
    (*matched)[matching[j]] = to[j];
  }
}

// A new keyframe for camera c at frame `next` every keyframe_interval frames: its image and where the points alone
// were found in it.
void FrameTracker::UpdateKeyframe(int c, int next, const View& upcoming) {
  if (options_.keyframe_interval <= 0 || std::abs(next - keyframe_frame_[c]) < options_.keyframe_interval) return;
  keyframe_frame_[c] = next;
  keyframe_image_[c] = upcoming.grey;
  keyframe_pixel_[c] = pixel_[c];
  for (cv::Point2f& pixel : keyframe_pixel_[c]) {
    if (pixel.x <= kNoPixelBelow) pixel = cv::Point2f(-1, -1);
  }
}

void FrameTracker::FitParts(int next, const std::vector<View>& upcoming, const std::vector<Eigen::Isometry3d>& guess,
                            const Observations& observed) {
  const std::vector<RegistrationView> registration = Cameras(upcoming);
  std::vector<Eigen::Isometry3d> body_poses;
  if (kinematics_ != nullptr) {
    std::vector<int> posed;
    for (int body : kinematic_bodies_) posed.push_back(std::max(body, 0));
    body_poses = kinematics_->Poses(episode_.frames[next], posed);
  }
  for (size_t p = 0; p < parts_.size(); ++p) {
    Part& part = parts_[p];
    if (part.body >= 0) {
      part.previous = part.pose;
      part.pose = body_poses[p] * part.body_at_query.inverse();
      ++result_.summary.kinematic_part_frames;
      continue;
    }
    FitPart(p, next, registration, guess[p], observed);
  }
}

void FrameTracker::FitPart(size_t p, int next, const std::vector<RegistrationView>& registration,
                           const Eigen::Isometry3d& guess, const Observations& observed) {
  Part& part = parts_[p];
  TrackerSummary& summary = result_.summary;
  std::vector<Vec3> from, to;
  for (int i : part.members) {
    for (const PointObservation& o : observed[i]) {
      from.push_back(queries_.point[i]);
      to.push_back(o.world);
    }
  }
  part.previous = part.pose;
  Eigen::Isometry3d start = guess;
  std::vector<Vec3> inlier_from, inlier_to;
  if (!from.empty()) {
    RobustFit fit = FitRigidRobust(from, to, guess, options_.part_inlier_m, options_.min_part_spread_m);
    start = fit.pose;
    if (!fit.rotation) ++summary.part_fits_translation;
    inlier_from = std::move(fit.inlier_from);
    inlier_to = std::move(fit.inlier_to);
  }
  const Refinement refined =
      RefinePartPose(start, inlier_from, inlier_to, part.model, part.mask_value, registration, options_.part_inlier_m,
                     options_.surface_max_distance_m, options_.surface_iterations);
  Eigen::Isometry3d pose = refined.pose;
  bool found = !inlier_from.empty() || refined.surface_matches > 0;
  if (RelocaliseLostPart(p, next, registration, guess, &pose)) found = true;
  if (!found) {
    ++summary.part_frames_held;
    return;
  }
  part.pose = pose;
  ++summary.part_fits_rigid;
}

// Lost: the part's masked depth is there but the posed model mostly lands elsewhere (surfaces the model never saw
// do not count against it); re-found by ICP from the prediction and from the data's centroid, each refined, the
// candidate with the most agreeing surface kept if clearly better. True when `pose` was replaced.
bool FrameTracker::RelocaliseLostPart(size_t p, int next, const std::vector<RegistrationView>& registration,
                                      const Eigen::Isometry3d& guess, Eigen::Isometry3d* pose) {
  const Part& part = parts_[p];
  if (part.model.point.empty()) return false;
  const double gate_m = options_.surface_max_distance_m / 2, margin_m = options_.surface_max_distance_m;
  const Agreement agreement = SurfaceAgreement(*pose, part.model, part.mask_value, registration, gate_m, margin_m);
  if (agreement.predicted >= kMinPredictedAgreement && agreement.ratio() >= kMinAgreement) return false;
  Random data_random{options_.seed + kDataSeedStep * static_cast<uint64_t>(next + 1) + kPartSeedStep * p};
  const std::vector<Vec3> data = PartData(registration, part.mask_value, options_.surface_points, &data_random);
  if (static_cast<int>(data.size()) < kMinRelocaliseData) return false;
  Agreement best = agreement;
  bool replaced = false;
  for (const Eigen::Isometry3d& from_pose : {guess, *pose}) {
    for (bool centre : {false, true}) {
      const Eigen::Isometry3d relocalised = RelocalisePart(from_pose, data, part.model.point, kIcpIterations, centre);
      const Refinement again =
          RefinePartPose(relocalised, {}, {}, part.model, part.mask_value, registration, options_.part_inlier_m,
                         options_.surface_max_distance_m, options_.surface_iterations);
      const Agreement candidate =
          SurfaceAgreement(again.pose, part.model, part.mask_value, registration, gate_m, margin_m);
      if (candidate.consistent > kBetterFactor * best.consistent + kBetterMargin &&
          candidate.ratio() >= kMinAgreement) {
        best = candidate;
        *pose = again.pose;
        replaced = true;
      }
    }
  }
  if (best.consistent > agreement.consistent) ++result_.summary.part_relocalised;
  return replaced;
}

// Points tracked alone: the mean of their observations, local rigidity, then their neighbours' motion for the
// unseen; parts' points follow their part, background stays.
void FrameTracker::UpdatePoints(const Observations& observed) {
  const int n = queries_.size();
  std::vector<Vec3> updated = position_;
  std::vector<bool> seen(n, false);
  for (int i = 0; i < n; ++i) {
    if (held_static_[i]) {
      seen[i] = true;
    } else if (part_of_[i] >= 0) {
      updated[i] = parts_[part_of_[i]].pose * queries_.point[i];
      seen[i] = true;
    } else if (Followed(i)) {
      updated[i] = followed_[i];
    } else if (!observed[i].empty()) {
      for (const PointObservation& o : observed[i]) {
        if (!filters_[i].Update(o)) ++result_.summary.filter_restarts;
      }
      updated[i] = filters_[i].position();
      seen[i] = true;
    }
  }
  if (options_.rigidity_tolerance_m > 0) CorrectByNeighbours(seen, &updated);
  // A point alone that no camera observed stays where it was. (Moving it with its seen neighbours' motion was
  // measured worse everywhere: on real depth their steps are noise and it random-walked, real sequence with the
  // static prior off 3D-AJ 25.3 against 31.1 held; also on renders, points alone: pick 57.2 / 57.6, drawer 46.1 /
  // 46.8, sensor-like pick 54.4 / 56.1.)
  for (int i = 0; i < n; ++i) result_.summary.unseen_held += seen[i] || Followed(i) ? 0 : 1;
  for (int i = 0; i < n; ++i) {
    if (!held_static_[i] && part_of_[i] < 0 && !Followed(i) && (updated[i] - filters_[i].position()).norm() > 0) {
      filters_[i].Reset(updated[i], updated[i] - position_[i]);  // moved by its neighbours
    }
  }
  position_ = updated;
}

// Local rigidity: a point whose own update disagrees with the rigid motion of its seen neighbours by more than
// rigidity_tolerance_m has slipped or been dragged; it takes its neighbours' motion instead.
void FrameTracker::CorrectByNeighbours(const std::vector<bool>& seen, std::vector<Vec3>* updated) {
  std::vector<Vec3> consensus = *updated;
  for (int i = 0; i < queries_.size(); ++i) {
    if (!seen[i] || held_static_[i] || part_of_[i] >= 0) continue;
    std::vector<Vec3> from, to;
    for (int j : neighbours_[i]) {
      if (seen[j]) {
        from.push_back(position_[j]);
        to.push_back((*updated)[j]);
      }
    }
    if (from.size() < kMinRigidityNeighbours) continue;
    const Vec3 fitted = FitRigid(from, to) * position_[i];
    if ((fitted - (*updated)[i]).norm() > options_.rigidity_tolerance_m) {
      consensus[i] = fitted;
      for (std::vector<cv::Point2f>& pixels : pixel_) pixels[i] = kNoPixel;  // the image position was wrong
      ++result_.summary.rigidity_corrected;
    }
  }
  *updated = consensus;
}

void FrameTracker::UpdateVisibility(int t, int next, const std::vector<View>& upcoming) {
  const std::vector<RegistrationView> cameras = Cameras(upcoming);
  const int n = queries_.size();
  for (int c = 0; c < num_cameras_; ++c) {
    for (int i = 0; i < n; ++i) {
      // A followed point: hidden where there is no depth; the margin widens by how far its neighbours were from
      // moving rigidly (its position is that uncertain where they moved it).
      DepthMargin margin = margin_;
      if (Followed(i)) margin.margin_m += follow_residual_[i];
      int verdict =
          VisibleIn(cameras[c], position_[i], NormalOf(i), queries_.segment[i], margin, options_.edge_jump_rel);
      if (Followed(i)) verdict = std::max(verdict, 0);
      Visible(c, next, i) = verdict < 0 ? Visible(c, t, i) : static_cast<uint8_t>(verdict);
      if (Visible(c, next, i) && !Visible(c, t, i) && !held_static_[i]) ++result_.summary.reacquired;
    }
  }
  for (int i = 0; i < n; ++i) result_.tracks.point(next, i) = position_[i].cast<float>();
}

}  // namespace p4d::tracker
