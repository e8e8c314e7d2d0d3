// Internal to the tracker: depth margins, the sensor's depth noise, and the geometric visibility test (see
// tracks/tracker/tracker.h for the method).
#pragma once

#include <vector>

#include "geometry/episode.h"
#include "tracks/tracker/normals.h"
#include "tracks/tracker/view.h"

namespace p4d::tracker {

// Depth consistency: |observed - expected| <= margin_m + margin_rel x z + kNoiseSigmas x sigma(z).
struct DepthMargin {
  double margin_m = 0;    // metres
  double margin_rel = 0;  // fraction of the depth
  DepthNoise noise;

  double Noise(double z_m) const { return noise.Sigma(z_m); }
  double At(double z_m) const { return margin_m + margin_rel * z_m + kNoiseSigmas * Noise(z_m); }
};

// The depth noise from how the depth of still surfaces (off the masks) changes between the query frame's `views` and
// the next frame (the previous for the last) and four frames spread over the episode. A fixed camera compares pixel
// with pixel; a moving one moves each pixel with the two poses and compares it with the depth where it lands, so
// the poses' error counts as noise too; changes above 5 % of the depth (moving things, edges) are not noise, holes
// are skipped; FitDepthNoise gives the model. With `quantisation_floor` (where the scene is expected to move, so
// that still surfaces are few), a sensor that quantises its depth (FitDepthQuantisation of the same frames: steps
// c z^2) has at least step / sqrt(12) at each depth. Zero with a single frame, or too few still pixels and no floor.
DepthNoise EstimateDepthNoise(const Episode& episode, const std::vector<View>& views,
                              const std::vector<RayTable>& rays, int query_frame, bool quantisation_floor);

// Where a world point projects in `view` and the depth there (DepthNear the predicted depth): false when it lies
// behind the camera, projects outside the image or finds no depth.
bool ProjectedDepth(const View& view, const CameraIntrinsics& intrinsics, const Vec3& world, double edge_jump_rel,
                    Eigen::Vector2d* pixel, double* observed_m, double* predicted_m);

// Visibility of a world point in one camera: it faces the camera (when its normal is known, non-zero), projects
// inside the image onto depth that matches its own — along the pixel centre's ray, on the point's tangent plane, so
// that slanted surfaces are judged fairly — and, with masks, onto its own segment (`segment` < 0: any).
// Returns 1 (visible), 0 (not) or -1 (unknown: no depth at or around the pixel — a sensor hole — on the point's
// own segment; the caller keeps the camera's previous verdict).
int VisibleIn(const RegistrationView& camera, const Vec3& world, const Vec3& normal, int segment,
              const DepthMargin& margin, double edge_jump_rel);

// A query's normal (world, unit, towards the cameras) from the query-frame depth of the cameras whose depth agrees
// with it: difference normals on clean depth, a plane fit on noisy depth, averaged; zero where none could be
// estimated.
Vec3 QueryNormal(const std::vector<RegistrationView>& cameras, const Vec3& query, const DepthMargin& margin,
                 double edge_jump_rel);

}  // namespace p4d::tracker
