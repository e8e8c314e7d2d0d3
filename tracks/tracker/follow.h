// Internal to the tracker: following image motion for points tracked alone (TrackerOptions::follow_motion) — a
// fixed camera before a moving scene, where the poses explain nothing and a point must go where the image goes.
//
// Each step, per camera, dense optical flow (OpenCV's DIS, forward and backward) moves a point's pixel; the point
// is observed there (lifted with the depth at the new pixel) when its neighbourhood is textured (the structure
// tensor's smaller eigenvalue, as Lucas-Kanade's own test), the flow is forward-backward consistent and the depth
// there is near its own. The observations of all cameras are averaged. Then motion is shared by neighbours on the
// same rigid surface: each point's nearest observed neighbours (by distance at the query frame, same group) give a
// robust rigid motion from the query frame to now; a point that was not observed (textureless, leaving the image,
// occluded) takes it, and an observed point that disagrees with it by more than follow_rigidity_m has slipped and
// takes it too. Only cameras where the point is visible observe it. It is visible where the tracker's geometric test
// passes (facing the camera, its own mask value, depth within the margin widened by the neighbours' residual from a
// rigid motion) and hidden where the pixel has no depth. Nothing is held still: a point moves with the evidence of
// its own pixels or of its neighbours'. Points on a depth edge are not observed (which side they are on is unknown).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "geometry/camera.h"
#include "tracks/tracker/view.h"

namespace p4d::tracker {

// One camera's step of dense flow: the forward and backward fields and the texture of the current image.
struct FollowFlow {
  cv::Mat forward, backward;  // CV_32FC2, pixels
  cv::Mat texture;            // CV_32F: the smaller eigenvalue of the structure tensor over a window, per pixel
};

// DIS (medium preset) from `current` to `upcoming` and back, and the texture of `current`; grey 8-bit images.
FollowFlow ComputeFollowFlow(const cv::Mat& current, const cv::Mat& upcoming);

// Where the pixel `from` lands in the upcoming image: false where its texture is below min_texture, the flow is
// not forward-backward consistent within max_fb_error_px, or it leaves the image.
bool FollowPixel(const FollowFlow& flow, const cv::Point2f& from, double min_texture, double max_fb_error_px,
                 cv::Point2f* to);

// For each point, the others of the same group (group < 0: none, and never a candidate) ordered by distance at
// the query frame, nearest first, at most max_candidates of them.
std::vector<std::vector<int>> NearestInGroup(const std::vector<Vec3>& query_points, const std::vector<int>& group,
                                             int max_candidates);

// The rigid motion of point i's neighbours: of `candidates` (nearest first), the first `neighbours` that are
// `observed`, their query-frame points fitted robustly (inliers within max(floor_m, 3 medians)) onto their current
// ones; that motion applied to i's query point into `moved`, and the root-mean-square residual of the inliers (how
// far the neighbours are from moving rigidly: depth noise, drift, another motion) into `residual_m`. False with
// fewer than 3 such neighbours.
bool NeighbourMotion(const std::vector<int>& candidates, const std::vector<Vec3>& query_points,
                     const std::vector<Vec3>& current, const std::vector<bool>& observed, int neighbours,
                     double floor_m, double min_spread_m, const Vec3& query_point, Vec3* moved, double* residual_m);

}  // namespace p4d::tracker
