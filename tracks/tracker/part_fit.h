// Internal to the tracker: a rigid part's pose from flow observations and its depth — robust rigid fits, the part's
// model from the query frame, Gauss-Newton registration to the masked depth of every camera, and re-finding a lost
// part by ICP. Included by the tracker's .cc files and unit tests only.
#pragma once

#include <map>
#include <set>
#include <vector>

#include "core/random.h"
#include "tracks/tracker/normals.h"
#include "tracks/tracker/view.h"

namespace p4d::tracker {

// Rigid transform (least squares, no scale: Eigen's Umeyama) taking `from` to `to`.
Eigen::Isometry3d FitRigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to);

// Robust rigid fit of to ≈ pose * from, started from `guess`: pairs whose residual under the current pose is
// below max(floor_m, 3 x median) are inliers and the pose is refitted on them, four rounds. With fewer than 3
// inliers, or inliers spread less than min_spread_m off a line, only the translation is updated.
struct RobustFit {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  int inliers = 0;
  std::vector<Vec3> inlier_from, inlier_to;  // the inlier pairs of the last round
  bool rotation = false;  // a full rigid fit (else translation only)
};

RobustFit FitRigidRobust(const std::vector<Vec3>& from, const std::vector<Vec3>& to, const Eigen::Isometry3d& guess,
                         double floor_m, double min_spread_m);

// A rigid part's shape as seen at the query frame: masked pixels of every camera lifted to world points, with the
// surface normal from the depth image (pointing towards the camera that saw it).
struct PartModel {
  std::vector<Vec3> point;   // world, query frame
  std::vector<Vec3> normal;  // world, unit
};

// The models of the parts (mask values) in `values`, from the query-frame views: every `stride`-th pixel of the
// part's mask away from depth edges whose right and lower neighbours are on the same part (for the normal), at most
// max_points per part (a seeded random subset).
std::map<int, PartModel> BuildPartModels(const std::vector<RegistrationView>& views, const std::set<int>& values,
                                         double edge_jump_rel, const DepthNoise& noise, int max_points, Random* random);

struct Refinement {
  Eigen::Isometry3d pose;
  int surface_matches = 0;  // model points matched to the part's depth in the last iteration
};

// Gauss-Newton over the part's pose (world, current from query frame) minimising, with Huber weights of scale
// huber_m, the distances of flow observations (query point -> observed point) and the point-to-plane distances of
// the model's points to the part's masked depth in every camera (projective association: the pixel the posed model
// point falls on, if it carries the part's mask value, faces the camera and lies within max_distance_m).
Refinement RefinePartPose(const Eigen::Isometry3d& start, const std::vector<Vec3>& flow_from,
                          const std::vector<Vec3>& flow_to, const PartModel& model, int mask_value,
                          const std::vector<RegistrationView>& views, double huber_m, double max_distance_m,
                          int iterations);

// The part's masked depth in every camera at this frame: every `stride`-th pixel carrying the mask value, lifted;
// at most max_points (a seeded random subset).
std::vector<Vec3> PartData(const std::vector<RegistrationView>& views, int mask_value, int max_points, Random* random);

// How well a posed model agrees with the part's masked depth: of the (model point, camera) pairs that face the
// camera, fall inside its image and are not hidden (observed depth not in front by more than margin_m),
// `consistent` land on the part's mask within gate_m of the observed surface.
struct Agreement {
  int predicted = 0;
  int consistent = 0;
  double ratio() const { return predicted > 0 ? static_cast<double>(consistent) / predicted : 0; }
};

Agreement SurfaceAgreement(const Eigen::Isometry3d& pose, const PartModel& model, int mask_value,
                           const std::vector<RegistrationView>& views, double gate_m, double margin_m);

// Re-finds a lost part: the posed model is moved onto the centroid of the part's data, then point-to-point ICP
// (each data point to its nearest model point, the closest 70 % kept) for `iterations` rounds.
Eigen::Isometry3d RelocalisePart(const Eigen::Isometry3d& pose, const std::vector<Vec3>& data,
                                 const std::vector<Vec3>& model, int iterations, bool centre);

}  // namespace p4d::tracker
