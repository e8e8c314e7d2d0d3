// Internal to the tracker: one pass of the tracker over the episode for the points of one query frame (RunTrack in
// tracker.cc runs one per query frame and merges them). The method is described in tracks/tracker/tracker.h; each
// stage below is one member function.
#pragma once

#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "tracks/tracker/part_fit.h"
#include "tracks/tracker/point_filter.h"
#include "tracks/tracker/queries.h"
#include "tracks/tracker/tracker.h"
#include "tracks/tracker/view.h"
#include "tracks/tracker/visibility.h"

namespace p4d::tracker {

// What every query frame's pass shares: the cameras' ray tables and what the mask values mean.
struct EpisodeContext {
  std::vector<RayTable> rays;            // per camera
  std::map<int, MaskValue> mask_values;  // from masks.yaml
};

class FrameTracker {
 public:
  FrameTracker(const Episode& episode, const TrackerOptions& options, const EpisodeContext& context, int query_frame,
               PosedBodies* robot);

  // Tracks `queries` (every point starts at the query frame) or, without, num_points sampled there, forward to the
  // last frame and backward to the first.
  TrackerResult Run(int num_points, const Tracks* queries, Progress* progress);

 private:
  // A rigid part: the foreground queries of one mask value.
  struct Part {
    int mask_value = 0;
    int body = -1;  // robot body posed by kinematics (TrackerInput::robot), -1 = tracked
    Eigen::Isometry3d body_at_query = Eigen::Isometry3d::Identity();  // that body's world pose at the query frame
    std::vector<int> members;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();      // current frame from query frame, world
    Eigen::Isometry3d previous = Eigen::Isometry3d::Identity();  // the pose one step earlier
    PartModel model;
  };
  // Per query: the world points its cameras' flow results lift to in the next frame, with their noise.
  using Observations = std::vector<std::vector<PointObservation>>;

  // ---- before the first step ----
  void SetUpQueries(int num_points, const Tracks* queries);
  void StartTracks();
  void GroupParts();
  void JoinHiddenQueries();
  void PoseKinematicParts();
  void BuildModels();
  void StartVisibilityAndTemplates();
  // ---- one step t -> next ----
  void Step(int t, int next, std::vector<View>* current);
  std::vector<Vec3> PredictPoints(const std::vector<Eigen::Isometry3d>& guess) const;
  void FlowCamera(int c, int t, const View& current, const View& upcoming, const std::vector<Vec3>& predicted,
                  Observations* observed);
  // Lifts flow result `to` of query i in the upcoming view, if its depth and mask agree; false when rejected.
  bool Observe(int i, const View& upcoming, const CameraIntrinsics& k, const std::vector<Vec3>& predicted,
               const cv::Point2f& to, Observations* observed);
  // LK from `from` (current image) to the upcoming one, starting at `guess`, with a window_px window,
  // forward-backward checked: the results into `tracked` (per query; rejected ones are left as they were).
  void FlowPoints(const cv::Mat& current, const cv::Mat& upcoming, const std::vector<cv::Point2f>& from,
                  const std::vector<cv::Point2f>& guess, const std::vector<int>& which, int window_px,
                  std::vector<cv::Point2f>* tracked);
  // The queries `which` matched from their `pixels` in a template image (x < 0: none) into the upcoming image,
  // starting at `starts`: the accepted matches into `matched` (rejected: error or shift too large).
  void MatchTemplates(const cv::Mat& image, const std::vector<cv::Point2f>& pixels, const cv::Mat& upcoming,
                      const std::vector<int>& which, const std::vector<cv::Point2f>& starts, int window_px,
                      std::vector<cv::Point2f>* matched);
  // follow_motion (follow.h): the points alone moved by dense flow and depth where textured, by their neighbours'
  // rigid motion elsewhere, into followed_.
  void FollowPointsAlone(int t, const std::vector<View>& current, const std::vector<View>& upcoming);
  // ... one camera's observations of them: sums of their lifted landing points, and how many.
  void FollowInCamera(int c, int t, const View& current, const View& upcoming, std::vector<Vec3>* sum,
                      std::vector<int>* count, std::vector<cv::Point2f>* landed);
  void StartFollowing();
  bool Followed(int i) const;  // a point alone, following the image
  void StartKeyframes();
  void UpdateKeyframe(int c, int next, const View& upcoming);
  void FitParts(int next, const std::vector<View>& upcoming, const std::vector<Eigen::Isometry3d>& guess,
                const Observations& observed);
  void FitPart(size_t p, int next, const std::vector<RegistrationView>& registration,
               const Eigen::Isometry3d& guess, const Observations& observed);
  bool RelocaliseLostPart(size_t p, int next, const std::vector<RegistrationView>& registration,
                          const Eigen::Isometry3d& guess, Eigen::Isometry3d* pose);
  void UpdatePoints(const Observations& observed);
  void CorrectByNeighbours(const std::vector<bool>& seen, std::vector<Vec3>* updated);
  void UpdateVisibility(int t, int next, const std::vector<View>& upcoming);

  std::vector<RegistrationView> Cameras(const std::vector<View>& frame_views) const;
  Vec3 NormalOf(int i) const;
  uint8_t& Visible(int c, int t, int i);

  const Episode& episode_;
  const TrackerOptions& options_;
  const EpisodeContext& context_;
  const int query_frame_;
  PosedBodies* const robot_;
  const int num_cameras_, num_frames_;
  bool have_masks_ = true;  // every camera has masks
  bool given_queries_ = false;
  bool follow_ = false;      // points alone follow the image (TrackerOptions::follow_motion resolved)

  std::vector<View> views_;  // the query frame's
  DepthMargin margin_;
  QuerySet queries_;
  std::vector<std::vector<int>> neighbours_;  // Delaunay-graph neighbours of each query (same class)
  std::vector<bool> held_static_;             // background: kept where it is in the world
  std::vector<Part> parts_;
  std::vector<int> part_of_;                  // -1 = tracked alone
  PosedBodies* kinematics_ = nullptr;         // robot_ when there are parts to pose
  std::vector<int> kinematic_bodies_;         // per part, -1 = tracked
  std::vector<Vec3> query_normal_;
  std::vector<Vec3> position_;                // current positions
  std::vector<PointFilter> filters_;          // per query tracked alone: its position filtered over the frames
  // follow_motion: per point alone, the others of its class nearest at the query frame, and where it was followed to.
  std::vector<std::vector<int>> follow_candidates_;
  std::vector<Vec3> followed_;
  std::vector<double> follow_residual_;  // ... and how far its neighbours were from moving rigidly, metres
  PointFilterNoise filter_noise_;
  std::vector<cv::Mat> template_image_;       // per camera: the query frame's grey image
  std::vector<std::vector<cv::Point2f>> template_pixel_;  // per camera and query; (-1, -1) = not visible there
  // Per camera and query tracked alone: where the flow found it in the current frame's image, (-1, -1) = unknown.
  // The next frame's flow starts there, not at the projection of its world position: with a moving camera the
  // poses' error (pixels on real recordings) would otherwise slide the point along the surface every frame.
  std::vector<std::vector<cv::Point2f>> pixel_;
  // Per camera: the last keyframe (its frame index, grey image, and where the points alone were found in it).
  std::vector<int> keyframe_frame_;
  std::vector<cv::Mat> keyframe_image_;
  std::vector<std::vector<cv::Point2f>> keyframe_pixel_;
  TrackerResult result_;
};

}  // namespace p4d::tracker
