// Internal to the tracker: surface normals from a depth image, for the parts' models and the queries' visibility.
#pragma once

#include <cmath>

#include "geometry/depth_noise.h"
#include "tracks/tracker/view.h"

namespace p4d::tracker {

using p4d::DepthNoise;

// Depth noise (sigma at 1 m, metres) below which depth counts as clean (exact renders): normals come from pixel
// differences there, from a plane fit over a window on noisier depth.
constexpr double kCleanDepthNoiseAt1m_m = 0.0005;
// The plane fit on noisy depth: (2 kPlaneHalfWindowPx + 1)^2 pixels, points within kPlaneBand_m of the centre,
// an RMS distance to the plane within kNormalTolerance_m + kNoiseSigmas x sigma(z).
constexpr int kPlaneHalfWindowPx = 2;
constexpr double kPlaneBand_m = 0.02;
constexpr double kNormalTolerance_m = 0.001;
// On clean depth, the difference normals of the queries are checked within kNormalTolerance_m + this x z.
constexpr double kCleanNormalToleranceRel = 0.001;
// Every depth comparison widens by this many standard deviations of the depth noise.
constexpr double kNoiseSigmas = 3;

// Depth that counts as clean (exact renders): difference normals instead of plane fits.
inline bool IsClean(const DepthNoise& noise) { return noise.Sigma(1.0) < kCleanDepthNoiseAt1m_m; }

// Surface normal at pixel (u, v): the least-squares plane of the lifted points of the (2 half + 1)^2 window that lie
// within band_m of the centre point (and, when mask_value >= 0, carry that mask value); at least 60 % of the
// window must take part and their RMS distance to the plane must stay under tol_m (so no normal at creases, thin
// rims and depth edges). Oriented towards the camera.
bool PlaneNormal(const RegistrationView& r, int u, int v, int half, double band_m, double tol_m, int mask_value,
                 Vec3* normal);

// Surface normal at pixel (u, v) from the 3 x 3 neighbourhood's lifted points: of the four planes through the
// centre and a horizontal and a vertical neighbour, the one that at least 7 of the 9 points lie on within tol_m;
// oriented towards the camera. False at creases, thin rims and depth edges, where no plane fits.
bool SurfaceNormal(const RegistrationView& r, int u, int v, double tol_m, Vec3* normal);

}  // namespace p4d::tracker
