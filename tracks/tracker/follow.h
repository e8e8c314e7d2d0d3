// Internal to the tracker: following image motion for points tracked alone (TrackerOptions::follow_motion) — a
// fixed camera before a moving scene, where the poses explain nothing and a point must go where the image goes.
//
// Each step, per camera, dense optical flow (OpenCV's DIS) moves a point's pixel; the point is observed there
// (lifted with the depth at the new pixel) when its neighbourhood is textured (the structure tensor's smaller
// eigenvalue, as Lucas-Kanade's own test), Lucas-Kanade back from there returns to where it started and the depth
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

// One camera's step of dense flow: the forward field and the texture of the current image.
struct FollowFlow {
  cv::Mat forward;  // CV_32FC2, pixels
  cv::Mat texture;  // CV_32F: the smaller eigenvalue of the structure tensor over a window, per pixel
};

// DIS (medium preset) from `current` to `upcoming`, and the texture of `current`; grey 8-bit images.
FollowFlow ComputeFollowFlow(const cv::Mat& current, const cv::Mat& upcoming);

// Where the pixels `from` of `current` land in `upcoming`, into `to` (per pixel; the result says which landed):
// not where their texture is below min_texture, where they leave the image, or where Lucas-Kanade back from the
// landing pixel (a wide window, lk_levels pyramid levels) returns farther than max_fb_error_px from where they
// started — a backward check at the cost of one sparse flow instead of a second dense one.
std::vector<bool> FollowPixels(const FollowFlow& flow, const cv::Mat& current, const cv::Mat& upcoming,
                               const std::vector<cv::Point2f>& from, double min_texture, double max_fb_error_px,
                               int lk_levels, std::vector<cv::Point2f>* to);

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
