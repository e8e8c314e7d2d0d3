#include "tracks/tracker.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "core/atomic_file.h"
#include "core/random.h"
#include "core/text_lines.h"
#include "core/yaml_fields.h"
#include "tracks/farthest_points.h"
#include "tracks/sim_internal.h"
#include "tracks/neighbour_graph.h"
#include "tracks/robot_kinematics.h"
#include "tracks/sim_model.h"

namespace p4d {
namespace fs = std::filesystem;

void TrackerOptions::Check() const {
  CheckOption(num_points >= 1 && num_points <= 100000, "TrackerOptions", "num_points", num_points,
              "must be in [1, 100000]");
  CheckOption(foreground_share >= 0 && foreground_share <= 1, "TrackerOptions", "foreground_share", foreground_share,
              "must be in [0, 1]");
  CheckOption(!query_frames.empty(), "TrackerOptions", "query_frames", "(none)", "must name at least one frame");
  for (int f : query_frames) CheckOption(f >= 0, "TrackerOptions", "query_frames", f, "must be >= 0");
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
  CheckOption(parts == "auto" || parts == "masks" || parts == "none", "TrackerOptions", "parts", parts,
              "must be auto, masks or none");
  CheckOption(part_inlier_m > 0, "TrackerOptions", "part_inlier_m", part_inlier_m, "must be > 0");
  CheckOption(min_part_spread_m >= 0, "TrackerOptions", "min_part_spread_m", min_part_spread_m, "must be >= 0");
  CheckOption(surface_points >= 0 && surface_points <= 100000, "TrackerOptions", "surface_points", surface_points,
              "must be in [0, 100000]");
  CheckOption(surface_max_distance_m > 0, "TrackerOptions", "surface_max_distance_m", surface_max_distance_m,
              "must be > 0");
  CheckOption(surface_iterations >= 1 && surface_iterations <= 100, "TrackerOptions", "surface_iterations",
              surface_iterations, "must be in [1, 100]");
  CheckOption(flow_points_per_part >= 0, "TrackerOptions", "flow_points_per_part", flow_points_per_part,
              "must be >= 0 (0 = all)");
  CheckOption(depth_noise_at_1m_m >= 0 || depth_noise_at_1m_m == -1, "TrackerOptions", "depth_noise_at_1m_m",
              depth_noise_at_1m_m, "must be >= 0 or -1 (estimate)");
  CheckOption(part_depth_gate_m >= 0, "TrackerOptions", "part_depth_gate_m", part_depth_gate_m, "must be >= 0");
  CheckOption(max_template_shift_px > 0, "TrackerOptions", "max_template_shift_px", max_template_shift_px,
              "must be > 0");
  CheckOption(max_template_error > 0, "TrackerOptions", "max_template_error", max_template_error, "must be > 0");
  CheckOption(neighbours >= 3 && neighbours <= 64, "TrackerOptions", "neighbours", neighbours, "must be in [3, 64]");
  CheckOption(max_neighbour_distance_m > 0, "TrackerOptions", "max_neighbour_distance_m", max_neighbour_distance_m,
              "must be > 0");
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
  if (std::none_of(frame.depth.data.begin(), frame.depth.data.end(), [](uint16_t d) { return d != 0; })) {
    throw InputError(episode.files[camera][frame_index].depth, "depth", "some valid (non-zero) depth", "all zero");
  }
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


// What each mask value means, from a rendered episode's masks.yaml (absent: every non-zero value is an object of
// unknown body).
struct MaskValue {
  PointLabel label = PointLabel::kObject;
  std::string body;  // the model body it shows, empty when not named
  bool rigid = true; // false: not one rigid body (an articulated robot seen as one segment): points tracked alone
};

std::map<int, MaskValue> ReadMaskValues(const Episode& episode) {
  std::map<int, MaskValue> masks;
  if (episode.masks_yaml.empty()) return masks;
  const fs::path path = episode.masks_yaml;
  const YAML::Node values = LoadYaml(path.string())["values"];
  if (!values.IsSequence()) {
    throw InputError(path.string(), "values", "a list of {value, body, label}", Describe(values));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    const Fields fields(path.string(), "values[" + std::to_string(i) + "]");
    MaskValue& mask = masks[fields.Get<int>(values[i], "value", "a mask value")];
    mask.label = fields.Get<std::string>(values[i], "label", "robot or object") == "robot" ? PointLabel::kRobot
                                                                                           : PointLabel::kObject;
    if (values[i]["body"]) mask.body = fields.Get<std::string>(values[i], "body", "a body name");
    if (values[i]["rigid"]) mask.rigid = fields.Get<bool>(values[i], "rigid", "true or false");
  }
  return masks;
}

// The label of mask value m (object when masks.yaml does not name it).
PointLabel LabelOf(const std::map<int, MaskValue>& masks, int m) {
  const auto it = masks.find(m);
  return it != masks.end() ? it->second.label : PointLabel::kObject;
}

// Rigid transform (least squares, no scale: Eigen's Umeyama) taking `from` to `to`.
Eigen::Isometry3d FitRigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  const Eigen::Map<const Eigen::Matrix3Xd> source(from.front().data(), 3, static_cast<Eigen::Index>(from.size()));
  const Eigen::Map<const Eigen::Matrix3Xd> target(to.front().data(), 3, static_cast<Eigen::Index>(to.size()));
  return Eigen::Isometry3d(Eigen::umeyama(source, target, false));
}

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
                         double floor_m, double min_spread_m) {
  RobustFit fit;
  fit.pose = guess;
  std::vector<double> residual(from.size());
  std::vector<Vec3> in_from, in_to;
  for (int round = 0; round < 4; ++round) {
    for (size_t k = 0; k < from.size(); ++k) residual[k] = (fit.pose * from[k] - to[k]).norm();
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double threshold = std::max(floor_m, 3 * sorted[sorted.size() / 2]);
    in_from.clear();
    in_to.clear();
    for (size_t k = 0; k < from.size(); ++k) {
      if (residual[k] <= threshold) {
        in_from.push_back(from[k]);
        in_to.push_back(to[k]);
      }
    }
    fit.inliers = static_cast<int>(in_from.size());
    fit.inlier_from = in_from;
    fit.inlier_to = in_to;
    if (in_from.empty()) return fit;
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : in_from) mean += p;
    mean /= static_cast<double>(in_from.size());
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const Vec3& p : in_from) covariance += (p - mean) * (p - mean).transpose();
    covariance /= static_cast<double>(in_from.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance, Eigen::EigenvaluesOnly);
    fit.rotation = in_from.size() >= 3 && eigen.eigenvalues()[1] > min_spread_m * min_spread_m;
    if (fit.rotation) {
      fit.pose = FitRigid(in_from, in_to);
    } else {
      Vec3 shift = Vec3::Zero();
      for (size_t k = 0; k < in_from.size(); ++k) shift += in_to[k] - fit.pose * in_from[k];
      fit.pose.translation() += shift / static_cast<double>(in_from.size());
    }
  }
  return fit;
}

// A rigid part's shape as seen at the query frame: masked pixels of every camera lifted to world points, with the
// surface normal from the depth image (pointing towards the camera that saw it).
struct PartModel {
  std::vector<Vec3> point;   // world, query frame
  std::vector<Vec3> normal;  // world, unit
};

// One camera's depth-and-mask data for the registration.
struct RegistrationView {
  const View* view;
  const CameraIntrinsics* intrinsics;
  const RayTable* rays;
};

// Point of pixel (u, v) in world, false without depth.
bool LiftPixel(const RegistrationView& r, int u, int v, Vec3* world) {
  const double z = r.view->depth.at(u, v) * r.view->depth_scale_m;
  const float x = r.rays->x(u, v), y = r.rays->y(u, v);
  if (z <= 0 || !std::isfinite(x)) return false;
  *world = r.view->world_from_camera * Vec3(x * z, y * z, z);
  return true;
}

// Surface normal at pixel (u, v): the least-squares plane of the lifted points of the (2 half + 1)^2 window that lie
// within band_m of the centre point (and, when mask_value >= 0, carry that mask value); at least 60 % of the
// window must take part and their RMS distance to the plane must stay under tol_m (so no normal at creases, thin
// rims and depth edges). Oriented towards the camera.
bool PlaneNormal(const RegistrationView& r, int u, int v, int half, double band_m, double tol_m, int mask_value,
                 Vec3* normal) {
  const View& view = *r.view;
  if (u < half || v < half || u + half >= view.depth.width || v + half >= view.depth.height) return false;
  Vec3 centre;
  if (!LiftPixel(r, u, v, &centre)) return false;
  Vec3 sum = Vec3::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  int count = 0;
  for (int dv = -half; dv <= half; ++dv) {
    for (int du = -half; du <= half; ++du) {
      if (mask_value >= 0 && view.mask.data[static_cast<size_t>(v + dv) * view.mask.width + u + du] != mask_value) {
        continue;
      }
      Vec3 p;
      if (!LiftPixel(r, u + du, v + dv, &p) || (p - centre).norm() > band_m) continue;
      sum += p - centre;
      outer += (p - centre) * (p - centre).transpose();
      ++count;
    }
  }
  const int window = (2 * half + 1) * (2 * half + 1);
  if (count < 3 || count * 10 < window * 6) return false;
  const Vec3 mean = sum / count;
  const Eigen::Matrix3d covariance = outer / count - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  if (eigen.eigenvalues()[0] > tol_m * tol_m) return false;
  *normal = eigen.eigenvectors().col(0).normalized();
  if (normal->dot(centre - view.world_from_camera.translation()) > 0) *normal = -*normal;
  return true;
}

// The models of the parts (mask values) in `values`, from the query-frame views: every `stride`-th pixel of the
// part's mask away from depth edges whose right and lower neighbours are on the same part (for the normal), at most
// max_points per part (a seeded random subset).
std::map<int, PartModel> BuildPartModels(const std::vector<RegistrationView>& views, const std::set<int>& values,
                                         double edge_jump_rel, double noise_1m, int max_points, Random* random) {
  std::map<int, PartModel> models;
  for (const RegistrationView& r : views) {
    const View& view = *r.view;
    if (view.mask.data.empty()) continue;
    for (int v = 1; v + 2 < view.depth.height; v += 2) {
      for (int u = 1; u + 2 < view.depth.width; u += 2) {
        const int m = view.mask.data[static_cast<size_t>(v) * view.mask.width + u];
        if (m == 0 || !values.count(m)) continue;
        if (view.mask.data[static_cast<size_t>(v) * view.mask.width + u + 1] != m ||
            view.mask.data[static_cast<size_t>(v + 1) * view.mask.width + u] != m) {
          continue;
        }
        bool edge = false;
        DepthNear(view, u, v, 0, edge_jump_rel, &edge);
        if (edge) continue;
        Vec3 p, right, down, normal = Vec3::Zero();
        if (!LiftPixel(r, u, v, &p)) continue;
        const double z = view.depth.at(u, v) * view.depth_scale_m;
        if (noise_1m < 0.0005) {
          // Clean depth: the difference normal of the pixel and its right and lower neighbours.
          if (!LiftPixel(r, u + 1, v, &right) || !LiftPixel(r, u, v + 1, &down)) continue;
          normal = (right - p).cross(down - p);
          if (normal.norm() <= 0) continue;
          normal.normalize();
          if (normal.dot(p - view.world_from_camera.translation()) > 0) normal = -normal;
        } else if (!PlaneNormal(r, u, v, 2, 0.02, 0.001 + 3 * noise_1m * z * z, m, &normal)) {
          continue;  // noisy depth: a plane over 5 x 5 pixels
        }
        models[m].point.push_back(p);
        models[m].normal.push_back(normal);
      }
    }
  }
  for (auto& [value, model] : models) {
    if (static_cast<int>(model.point.size()) <= max_points) continue;
    // Partial Fisher-Yates: a seeded subset, in a deterministic order.
    for (int k = 0; k < max_points; ++k) {
      const size_t j = k + static_cast<size_t>(random->Uniform() * (model.point.size() - k));
      std::swap(model.point[k], model.point[j]);
      std::swap(model.normal[k], model.normal[j]);
    }
    model.point.resize(max_points);
    model.normal.resize(max_points);
  }
  return models;
}

// Surface normal at pixel (u, v) from the 3 x 3 neighbourhood's lifted points: of the four planes through the
// centre and a horizontal and a vertical neighbour, the one that at least 7 of the 9 points lie on within tol_m;
// oriented towards the camera. False at creases, thin rims and depth edges, where no plane fits.
bool SurfaceNormal(const RegistrationView& r, int u, int v, double tol_m, Vec3* normal) {
  const View& view = *r.view;
  if (u < 1 || v < 1 || u + 1 >= view.depth.width || v + 1 >= view.depth.height) return false;
  Vec3 p[3][3];
  bool valid[3][3];
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) valid[dv + 1][du + 1] = LiftPixel(r, u + du, v + dv, &p[dv + 1][du + 1]);
  }
  if (!valid[1][1]) return false;
  const Vec3& centre = p[1][1];
  int best = 0;
  for (int h : {0, 2}) {
    for (int w : {0, 2}) {
      if (!valid[1][h] || !valid[w][1]) continue;
      Vec3 n = (p[1][h] - centre).cross(p[w][1] - centre);
      if (n.norm() <= 0) continue;
      n.normalize();
      int on_plane = 0;
      for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 3; ++x) on_plane += valid[y][x] && std::abs(n.dot(p[y][x] - centre)) <= tol_m;
      }
      if (on_plane > best) {
        best = on_plane;
        *normal = n;
      }
    }
  }
  if (best < 7) return false;
  if (normal->dot(centre - view.world_from_camera.translation()) > 0) *normal = -*normal;
  return true;
}

// Calls visit(p, n, p_camera, registration_view, u, v) for every (model point, camera with masks) pair whose posed
// point `p` (normal `n`, world) lies in front of the camera, faces it and projects inside its image at (u, v).
template <typename Visit>
void ForEachModelProjection(const Eigen::Isometry3d& pose, const PartModel& model,
                            const std::vector<RegistrationView>& views, Visit visit) {
  for (size_t k = 0; k < model.point.size(); ++k) {
    const Vec3 p = pose * model.point[k];
    const Vec3 n = pose.linear() * model.normal[k];
    for (const RegistrationView& rv : views) {
      const View& view = *rv.view;
      if (view.mask.data.empty()) continue;
      const Vec3 pc = view.camera_from_world * p;
      if (pc.z() <= 0 || (view.camera_from_world.linear() * n).dot(pc) >= 0) continue;  // behind or facing away
      const Eigen::Vector2d px = rv.intrinsics->Project(pc);
      const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
      if (u < 0 || v < 0 || u >= view.depth.width || v >= view.depth.height) continue;
      visit(p, n, pc, rv, u, v);
    }
  }
}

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
                          int iterations) {
  Refinement result{start};
  for (int iteration = 0; iteration < iterations; ++iteration) {
    const Eigen::Isometry3d& pose = result.pose;
    Vec3 centre = Vec3::Zero();
    int centre_count = 0;
    for (const Vec3& p : flow_from) centre += pose * p, ++centre_count;
    for (const Vec3& p : model.point) centre += pose * p, ++centre_count;
    if (centre_count == 0) return result;
    centre /= centre_count;
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    auto add = [&](const Eigen::Matrix<double, 1, 6>& j, double r) {
      const double w = std::abs(r) <= huber_m ? 1.0 : huber_m / std::abs(r);
      h += w * j.transpose() * j;
      g += w * j.transpose() * r;
    };
    for (size_t k = 0; k < flow_from.size(); ++k) {
      const Vec3 p = pose * flow_from[k];
      const Vec3 r = p - flow_to[k];
      const double norm = r.norm();
      const double w = norm <= huber_m ? 1.0 : huber_m / norm;
      Eigen::Matrix<double, 3, 6> j;
      const Vec3 q = p - centre;
      j.leftCols<3>() << 0, q.z(), -q.y(), -q.z(), 0, q.x(), q.y(), -q.x(), 0;  // d(ω × q)/dω = -[q]x
      j.rightCols<3>().setIdentity();
      h += w * j.transpose() * j;
      g += w * j.transpose() * r;
    }
    int matches = 0;
    // Coarse to fine: the association gate starts at 3x max_distance_m and reaches it half-way.
    const double gate_m = max_distance_m * std::max(1.0, 3.0 - 4.0 * iteration / std::max(1, iterations));
    ForEachModelProjection(pose, model, views, [&](const Vec3& p, const Vec3& n, const Vec3&,
                                                   const RegistrationView& rv, int u, int v) {
      const View& view = *rv.view;
      if (view.mask.data[static_cast<size_t>(v) * view.mask.width + u] != mask_value) return;
      Vec3 d;
      if (!LiftPixel(rv, u, v, &d) || (p - d).norm() > gate_m) return;
      const Vec3 q = p - centre;
      Eigen::Matrix<double, 1, 6> j;
      j << q.cross(n).transpose(), n.transpose();
      add(j, n.dot(p - d));
      ++matches;
    });
    result.surface_matches = matches;
    if (h.trace() <= 0) return result;
    h.diagonal().array() += 1e-9 + 1e-6 * h.trace();
    const Eigen::Matrix<double, 6, 1> x = h.ldlt().solve(-g);
    if (!x.allFinite()) return result;
    const Vec3 omega = x.head<3>();
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    const double angle = omega.norm();
    if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    delta.translation() = centre + x.tail<3>() - delta.linear() * centre;
    result.pose = delta * pose;
    if (x.norm() < 1e-7) break;
  }
  return result;
}

// The part's masked depth in every camera at this frame: every `stride`-th pixel carrying the mask value, lifted;
// at most max_points (a seeded random subset).
std::vector<Vec3> PartData(const std::vector<RegistrationView>& views, int mask_value, int max_points, Random* random) {
  std::vector<Vec3> data;
  for (const RegistrationView& r : views) {
    const View& view = *r.view;
    if (view.mask.data.empty()) continue;
    for (int v = 0; v < view.depth.height; v += 2) {
      for (int u = 0; u < view.depth.width; u += 2) {
        if (view.mask.data[static_cast<size_t>(v) * view.mask.width + u] != mask_value) continue;
        Vec3 p;
        if (LiftPixel(r, u, v, &p)) data.push_back(p);
      }
    }
  }
  if (static_cast<int>(data.size()) > max_points) {
    for (int k = 0; k < max_points; ++k) {
      std::swap(data[k], data[k + static_cast<size_t>(random->Uniform() * (data.size() - k))]);
    }
    data.resize(max_points);
  }
  return data;
}

// How well a posed model agrees with the part's masked depth: of the (model point, camera) pairs that face the
// camera, fall inside its image and are not hidden (observed depth not in front by more than margin_m),
// `consistent` land on the part's mask within gate_m of the observed surface.
struct Agreement {
  int predicted = 0;
  int consistent = 0;
  double ratio() const { return predicted > 0 ? static_cast<double>(consistent) / predicted : 0; }
};

Agreement SurfaceAgreement(const Eigen::Isometry3d& pose, const PartModel& model, int mask_value,
                           const std::vector<RegistrationView>& views, double gate_m, double margin_m) {
  Agreement agreement;
  ForEachModelProjection(pose, model, views, [&](const Vec3& p, const Vec3&, const Vec3& pc,
                                                 const RegistrationView& rv, int u, int v) {
    const View& view = *rv.view;
    const double z = view.depth.at(u, v) * view.depth_scale_m;
    if (z > 0 && z < pc.z() - margin_m) return;  // hidden behind something else
    ++agreement.predicted;
    Vec3 d;
    if (view.mask.data[static_cast<size_t>(v) * view.mask.width + u] == mask_value && LiftPixel(rv, u, v, &d) &&
        (p - d).norm() <= gate_m) {
      ++agreement.consistent;
    }
  });
  return agreement;
}

// Re-finds a lost part: the posed model is moved onto the centroid of the part's data, then point-to-point ICP
// (each data point to its nearest model point, the closest 70 % kept) for `iterations` rounds.
Eigen::Isometry3d RelocalisePart(const Eigen::Isometry3d& pose, const std::vector<Vec3>& data,
                                 const std::vector<Vec3>& model, int iterations, bool centre) {
  Eigen::Isometry3d current = pose;
  Vec3 data_centre = Vec3::Zero(), model_centre = Vec3::Zero();
  for (const Vec3& d : data) data_centre += d;
  for (const Vec3& m : model) model_centre += pose * m;
  data_centre /= static_cast<double>(data.size());
  model_centre /= static_cast<double>(model.size());
  if (centre) current.pretranslate(data_centre - model_centre);
  std::vector<std::pair<double, size_t>> nearest(data.size());
  for (int iteration = 0; iteration < iterations; ++iteration) {
    std::vector<Vec3> posed;
    for (const Vec3& m : model) posed.push_back(current * m);
    for (size_t k = 0; k < data.size(); ++k) {
      nearest[k] = {std::numeric_limits<double>::infinity(), 0};
      for (size_t j = 0; j < posed.size(); ++j) {
        const double d2 = (posed[j] - data[k]).squaredNorm();
        if (d2 < nearest[k].first) nearest[k] = {d2, j};
      }
    }
    std::vector<size_t> order(data.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    const size_t keep = std::max<size_t>(3, order.size() * 7 / 10);
    std::nth_element(order.begin(), order.begin() + std::min(keep, order.size()) - 1, order.end(),
                     [&](size_t a, size_t b) { return nearest[a].first < nearest[b].first; });
    std::vector<Vec3> from, to;
    for (size_t k = 0; k < std::min(keep, order.size()); ++k) {
      from.push_back(model[nearest[order[k]].second]);
      to.push_back(data[order[k]]);
    }
    if (from.size() < 3) break;
    current = FitRigid(from, to);
  }
  return current;
}

// What every query frame's pass shares: the cameras' ray tables and what the mask values mean.
struct EpisodeContext {
  std::vector<RayTable> rays;            // per camera
  std::map<int, MaskValue> mask_values;  // from masks.yaml
};

// Tracks the points that start at one query frame: `queries` (all at query_frame) or, without, num_points
// sampled there. The core of RunTrack, which splits the points by query frame.
TrackerResult TrackFromFrame(const Episode& episode, const TrackerOptions& options, const EpisodeContext& context,
                             int query_frame, int num_points, const Tracks* queries, Progress* progress) {
  const int num_frames = episode.num_frames(), num_cameras = episode.num_cameras();
  const std::map<int, MaskValue>& mask_values = context.mask_values;
  bool have_masks = true;
  for (int c = 0; c < num_cameras; ++c) have_masks = have_masks && episode.has_masks(c);
  const bool use_parts = have_masks && (options.parts == "masks" ||
                                        (options.parts == "auto" &&
                                         !episode.masks_yaml.empty()));

  // ---- queries ----
  std::vector<View> views(num_cameras);
  for (int c = 0; c < num_cameras; ++c) views[c] = LoadView(episode, c, query_frame);
  const std::vector<RayTable>& rays = context.rays;
  // Depth noise: given, or estimated from how the depth of still pixels (off the masks) changes between the query
  // frame and the next one, as sigma(z) = sigma_1m * z^2 (the median of |dz| / z^2 over such pixels, scaled to a
  // standard deviation of one frame). Every depth test widens its margin by three sigma.
  double noise_1m = options.depth_noise_at_1m_m;
  if (noise_1m < 0) {
    noise_1m = 0;
    bool all_fixed_cameras = true;
    for (const RigCamera& camera : episode.rig.cameras) all_fixed_cameras = all_fixed_cameras && !camera.is_moving();
    if (all_fixed_cameras && num_frames >= 2) {
      const int other = query_frame + 1 < num_frames ? query_frame + 1 : query_frame - 1;
      std::vector<float> ratios;
      for (int c = 0; c < num_cameras; ++c) {
        const View second = LoadView(episode, c, other);
        const View& first = views[c];
        for (size_t k = 0; k < first.depth.data.size(); k += 3) {
          if (!first.mask.data.empty() && (first.mask.data[k] != 0 || second.mask.data[k] != 0)) continue;
          const double a = first.depth.data[k] * first.depth_scale_m, b = second.depth.data[k] * second.depth_scale_m;
          if (a <= 0 || b <= 0 || std::abs(a - b) > 0.05 * a) continue;
          ratios.push_back(static_cast<float>(std::abs(a - b) / (a * a)));
        }
      }
      if (ratios.size() >= 100) {
        std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
        noise_1m = ratios[ratios.size() / 2] * 1.4826 / std::sqrt(2.0);
      }
    }
  }
  auto noise_at = [noise_1m](double z) { return noise_1m * z * z; };
  auto margin_at = [&](double z) {
    return options.depth_margin_m + options.depth_margin_rel * z + 3 * noise_at(z);
  };
  std::vector<Vec3> query;
  std::vector<uint8_t> labels;
  std::vector<bool> foreground;
  std::vector<int> segment;  // mask value of the query (-1 = unknown)
  TrackerResult result;
  if (queries != nullptr) {
    for (int n = 0; n < queries->num_points; ++n) {
      query.push_back(queries->point(query_frame, n).cast<double>());
      labels.push_back(queries->label[n]);
      foreground.push_back(queries->label[n] == static_cast<uint8_t>(PointLabel::kRobot) ||
                           queries->label[n] == static_cast<uint8_t>(PointLabel::kObject));
      segment.push_back(-1);  // from the masks below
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
    Random random{options.seed + 0x9e37ULL * static_cast<uint64_t>(query_frame)};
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
    int n_fg = static_cast<int>(std::lround(num_points * options.foreground_share));
    n_fg = std::min<int>(n_fg, static_cast<int>(fg.size()));
    const int n_bg = std::min<int>(num_points - n_fg, static_cast<int>(bg.size()));
    if (n_bg < num_points - n_fg) n_fg = std::min<int>(num_points - n_bg, static_cast<int>(fg.size()));
    for (size_t i : FarthestPoints(fg, n_fg, &random)) {
      query.push_back(fg[i]);
      labels.push_back(static_cast<uint8_t>(LabelOf(mask_values, fg_mask[i])));
      foreground.push_back(true);
      segment.push_back(fg_mask[i]);
    }
    for (size_t i : FarthestPoints(bg, n_bg, &random)) {
      query.push_back(bg[i]);
      labels.push_back(static_cast<uint8_t>(any_mask ? PointLabel::kBackground : PointLabel::kUnknown));
      foreground.push_back(false);
      segment.push_back(any_mask ? 0 : -1);
    }
  }
  const int n = static_cast<int>(query.size());

  // Neighbours among the query points of the same class (Delaunay graph).
  std::vector<int> group(n);
  for (int i = 0; i < n; ++i) group[i] = 2 * labels[i] + (foreground[i] ? 1 : 0);
  const std::vector<std::vector<int>> neighbours =
      DelaunayNeighbours(query, group, options.neighbours, options.max_neighbour_distance_m);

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
  auto vis = [&](int c, int t, int i) -> uint8_t& {
    return tracks.visible_per_camera[c * pairs + static_cast<size_t>(t) * n + i];
  };

  // The depth at the point's pixel in a camera: false when it projects behind or outside, or there is no depth.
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
  auto mask_at = [](const View& view, double x, double y) -> int {
    if (view.mask.data.empty()) return -1;
    const int u = static_cast<int>(std::lround(x)), v = static_cast<int>(std::lround(y));
    if (u < 0 || v < 0 || u >= view.mask.width || v >= view.mask.height) return -1;
    return view.mask.data[static_cast<size_t>(v) * view.mask.width + u];
  };
  // Visible in a camera: the point faces the camera (when its normal is known), projects onto depth that matches
  // its own — along the pixel centre's ray, on the point's tangent plane, so that slanted surfaces are judged
  // fairly — and, with masks, onto its own segment.
  // Returns 1 (visible), 0 (not) or -1 (unknown: no depth at or around the pixel — a sensor hole — on the
  // point's own segment; the caller keeps the camera's previous verdict).
  auto visible_in = [&](int c, const View& view, const Vec3& world, const Vec3& normal, int point_segment) -> int {
    const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
    const Vec3 p = view.camera_from_world * world;
    if (p.z() <= 0) return 0;
    const Eigen::Vector2d pixel = k.Project(p);
    const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
    if (u < 0 || v < 0 || u >= view.depth.width || v >= view.depth.height) return 0;
    const int m = mask_at(view, pixel.x(), pixel.y());
    const bool own_segment = point_segment < 0 || m < 0 || m == point_segment;
    double expected = p.z();
    if (normal.squaredNorm() > 0) {
      const Vec3 n_camera = view.camera_from_world.linear() * normal;
      if (n_camera.dot(p) >= 0) return 0;  // faces away
      const Vec3 ray(rays[c].x(u, v), rays[c].y(u, v), 1.0);
      const double along = n_camera.dot(ray);
      if (std::isfinite(ray.x()) && std::abs(along) > 0.05 * ray.norm()) expected = n_camera.dot(p) / along;
    }
    double observed = view.depth.at(u, v) * view.depth_scale_m;
    if (observed <= 0) {
      observed = DepthNear(view, u, v, expected, options.edge_jump_rel, nullptr);
      if (observed <= 0) return own_segment ? -1 : 0;
    }
    if (std::abs(observed - expected) > margin_at(expected)) return 0;
    return own_segment ? 1 : 0;
  };

  // Segments of given queries: the mask value under the query in the cameras whose depth agrees (majority), else
  // that of the nearest query of the same label within 3 cm that has one.
  if (queries != nullptr && have_masks) {
    for (int i = 0; i < n; ++i) {
      std::map<int, int> votes;
      int background_votes = 0;
      for (int c = 0; c < num_cameras; ++c) {
        const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
        Eigen::Vector2d pixel;
        double observed = 0, predicted = 0;
        if (depth_check(views[c], k, query[i], &pixel, &observed, &predicted) &&
            std::abs(observed - predicted) <= margin_at(predicted)) {
          const int m = mask_at(views[c], pixel.x(), pixel.y());
          if (m > 0 || !foreground[i]) ++votes[m];  // a foreground point on background pixels: an edge ...
          if (m == 0 && foreground[i]) ++background_votes;
        }
      }
      // ... unless every camera that sees it, two at least, sees it on the background: the masks call it static scene (an
      // object that never moves, say), and it is held like the background.
      int foreground_votes = 0;
      for (const auto& [value, count] : votes) foreground_votes += count;
      if (foreground[i] && background_votes >= 2 && foreground_votes == 0) {
        foreground[i] = false;
        votes.clear();
        votes[0] = background_votes;
      }
      int best = 0;
      for (const auto& [value, count] : votes) {
        if (count > best) {
          best = count;
          segment[i] = value;
        }
      }
      if (!foreground[i] && segment[i] < 0) segment[i] = 0;
    }
    for (int i = 0; i < n; ++i) {
      if (segment[i] >= 0) continue;
      double nearest = 0.03 * 0.03;
      int found = -1;
      for (int j = 0; j < n; ++j) {
        const double d = (query[j] - query[i]).squaredNorm();
        if (segment[j] > 0 && labels[j] == labels[i] && d < nearest) {
          nearest = d;
          found = segment[j];
        }
      }
      segment[i] = found;
    }
  }

  // Background queries (outside the foreground masks, or labelled background) are the static scene: they keep
  // their world position — also when a camera moves, its per-frame pose is known — and only their visibility is
  // decided, frame by frame.
  std::vector<bool> held_static(n, false);
  for (int i = 0; i < n; ++i) {
    held_static[i] = options.static_background && (have_masks || queries != nullptr) && !foreground[i];
  }
  // Rigid parts: the foreground queries of one mask value.
  struct Part {
    int mask_value = 0;
    int body = -1;  // robot body posed by kinematics (robot_model), -1 = tracked
    Eigen::Isometry3d body_at_query = Eigen::Isometry3d::Identity();  // that body's world pose at the query frame
    std::vector<int> members;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();      // current frame from query frame, world
    Eigen::Isometry3d previous = Eigen::Isometry3d::Identity();  // the pose one step earlier
    PartModel model;
  };
  std::vector<Part> parts;
  std::vector<int> part_of(n, -1);
  if (use_parts) {
    std::map<int, int> index_of_value;
    for (int i = 0; i < n; ++i) {
      if (held_static[i] || segment[i] <= 0) continue;
      const auto named = mask_values.find(segment[i]);
      if (named != mask_values.end() && !named->second.rigid) continue;  // tracked alone
      auto [it, inserted] = index_of_value.emplace(segment[i], static_cast<int>(parts.size()));
      if (inserted) {
        parts.emplace_back();
        parts.back().mask_value = segment[i];
      }
      parts[it->second].members.push_back(i);
      part_of[i] = it->second;
    }
    // Foreground queries without a segment (hidden in every camera at the query frame) move with the part of
    // the nearest query of the same label within 10 cm; their visibility is not tied to a mask value.
    std::vector<int> joined(n, -1);
    for (int i = 0; i < n; ++i) {
      if (held_static[i] || !foreground[i] || part_of[i] >= 0 || segment[i] > 0) continue;
      double nearest = 0.1 * 0.1;
      for (int j = 0; j < n; ++j) {
        const double d = (query[j] - query[i]).squaredNorm();
        if (part_of[j] >= 0 && labels[j] == labels[i] && d < nearest) {
          nearest = d;
          joined[i] = part_of[j];
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      if (joined[i] < 0) continue;
      part_of[i] = joined[i];
      parts[joined[i]].members.push_back(i);
      ++result.summary.joined_parts;
    }
  }
  result.summary.parts = static_cast<int>(parts.size());
  // Robot parts posed by forward kinematics: the mask value's body (masks.yaml) is a body of the robot model.
  std::optional<RobotKinematics> kinematics;
  std::vector<int> kinematic_bodies;  // per part, -1 = tracked
  if (!options.robot_model.empty() && !parts.empty()) {
    kinematics.emplace(options.robot_model, episode);
    for (Part& part : parts) {
      const auto it = mask_values.find(part.mask_value);
      const bool named_robot = it != mask_values.end() && it->second.label == PointLabel::kRobot &&
                               !it->second.body.empty();
      part.body = named_robot ? kinematics->FindPosedBody(it->second.body) : -1;
      kinematic_bodies.push_back(part.body);
      result.summary.kinematic_parts += part.body >= 0;
    }
    std::vector<int> posed;
    for (int body : kinematic_bodies) posed.push_back(std::max(body, 0));
    const std::vector<Eigen::Isometry3d> at_query = kinematics->Poses(episode.frames[query_frame], posed);
    for (size_t p = 0; p < parts.size(); ++p) parts[p].body_at_query = at_query[p];
  }
  result.summary.depth_noise_at_1m_m = noise_1m;
  auto registration_views = [&](const std::vector<View>& frame_views) {
    std::vector<RegistrationView> r;
    for (int c = 0; c < num_cameras; ++c) r.push_back({&frame_views[c], &episode.rig.cameras[c].intrinsics, &rays[c]});
    return r;
  };
  if (!parts.empty() && options.surface_points > 0) {
    std::set<int> values;
    for (const Part& part : parts) values.insert(part.mask_value);
    Random model_random{options.seed ^ 0x9e3779b97f4a7c15ULL};
    std::map<int, PartModel> models =
        BuildPartModels(registration_views(views), values, options.edge_jump_rel, noise_1m, options.surface_points,
                        &model_random);
    for (Part& part : parts) part.model = std::move(models[part.mask_value]);
  }

  // Query normals from the query-frame depth of the cameras that see the point (central differences over
  // +-2 pixels, off depth edges), oriented towards the cameras; zero where none could be estimated.
  std::vector<Vec3> query_normal(n, Vec3::Zero());
  for (int i = 0; i < n; ++i) {
    Vec3 sum = Vec3::Zero();
    for (int c = 0; c < num_cameras; ++c) {
      const RegistrationView r{&views[c], &episode.rig.cameras[c].intrinsics, &rays[c]};
      Eigen::Vector2d pixel;
      double observed = 0, predicted = 0;
      if (!depth_check(views[c], *r.intrinsics, query[i], &pixel, &observed, &predicted) ||
          std::abs(observed - predicted) > margin_at(predicted)) {
        continue;
      }
      const int u = static_cast<int>(std::lround(pixel.x())), v = static_cast<int>(std::lround(pixel.y()));
      Vec3 normal = Vec3::Zero();
      const bool clean = noise_1m < 0.0005;
      if (clean && !SurfaceNormal(r, u, v, 0.001 + 0.001 * predicted, &normal)) continue;
      if (!clean && !PlaneNormal(r, u, v, 2, 0.02, 0.001 + 3 * noise_at(predicted), -1, &normal)) continue;
      sum += normal;
    }
    if (sum.norm() > 0) query_normal[i] = sum.normalized();
  }
  auto normal_of = [&](int i) -> Vec3 {
    return part_of[i] >= 0 ? Vec3(parts[part_of[i]].pose.linear() * query_normal[i]) : query_normal[i];
  };

  std::vector<Vec3> position = query;
  std::vector<Vec3> velocity(n, Vec3::Zero());  // per step, for the flow's initial guess
  for (int c = 0; c < num_cameras; ++c) {
    for (int i = 0; i < n; ++i) {
      vis(c, query_frame, i) = visible_in(c, views[c], position[i], query_normal[i], segment[i]) != 0;
    }
  }
  for (int i = 0; i < n; ++i) tracks.point(query_frame, i) = position[i].cast<float>();
  // Query-frame templates: each camera's query image and the query's pixel in it, where it was visible.
  std::vector<cv::Mat> template_image(num_cameras);
  std::vector<std::vector<cv::Point2f>> template_pixel(num_cameras, std::vector<cv::Point2f>(n));
  for (int c = 0; c < num_cameras; ++c) {
    template_image[c] = views[c].grey;
    const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
    for (int i = 0; i < n; ++i) {
      if (!vis(c, query_frame, i)) {
        template_pixel[c][i] = cv::Point2f(-1, -1);
        continue;
      }
      const Eigen::Vector2d px = k.Project(views[c].camera_from_world * query[i]);
      template_pixel[c][i] = cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y()));
    }
  }

  // ---- one step t -> next ----
  TrackerSummary& summary = result.summary;
  const cv::Size window(options.lk_window_px, options.lk_window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  auto step = [&](int t, int next, std::vector<View>& current) {
    std::vector<View> upcoming(num_cameras);
    for (int c = 0; c < num_cameras; ++c) upcoming[c] = LoadView(episode, c, next);
    // Constant-velocity predictions: of each part's pose, and of every point.
    std::vector<Eigen::Isometry3d> guess(parts.size());
    for (size_t p = 0; p < parts.size(); ++p) guess[p] = parts[p].pose * parts[p].previous.inverse() * parts[p].pose;
    std::vector<Vec3> predicted(n);
    for (int i = 0; i < n; ++i) {
      if (held_static[i]) {
        predicted[i] = position[i];
      } else if (part_of[i] >= 0) {
        predicted[i] = guess[part_of[i]] * query[i];
      } else {
        predicted[i] = position[i] + velocity[i];
      }
    }
    std::vector<std::vector<Vec3>> observed_world(n);
    for (int c = 0; c < num_cameras; ++c) {
      const CameraIntrinsics& k = episode.rig.cameras[c].intrinsics;
      const View& view = upcoming[c];
      // One flow result: lift it if it lands inside, on depth consistent with the prediction and on the point's
      // own segment.
      auto observe = [&](int i, const cv::Point2f& from, const cv::Point2f& to) {
        const int u = static_cast<int>(std::lround(to.x)), v = static_cast<int>(std::lround(to.y));
        if (u < 0 || v < 0 || u >= view.depth.width || v >= view.depth.height) {
          ++summary.flow_rejected;
          return;
        }
        const double expected = (view.camera_from_world * predicted[i]).z();
        const double depth = DepthNear(view, u, v, expected, options.edge_jump_rel, nullptr);
        // A part's point is judged against a prediction that may be centimetres off when the part accelerates:
        // its depth only has to be near (the mask check below and the robust fit do the rest).
        const double margin = part_of[i] >= 0 && segment[i] > 0
                                  ? std::max(margin_at(expected), options.part_depth_gate_m)
                                  : margin_at(expected);
        if (depth <= 0 || depth < expected - margin) {
          ++summary.occluded;
          return;
        }
        if (depth > expected + margin) {
          ++summary.slipped;
          return;
        }
        const int m = mask_at(view, to.x, to.y);
        if (segment[i] >= 0 && m >= 0 && m != segment[i]) {
          ++summary.off_segment;
          return;
        }
        // A point tracked alone that did not move in the image (and whose depth agrees) keeps its position:
        // re-lifting it every frame would random-walk it along slanted surfaces by the flow's sub-pixel noise.
        if (part_of[i] < 0 && std::hypot(to.x - from.x, to.y - from.y) < options.still_px) {
          observed_world[i].push_back(position[i]);
          return;
        }
        Vec3 ray;
        if (!k.PixelToRay(Eigen::Vector2d(to.x, to.y), &ray)) return;
        observed_world[i].push_back(view.world_from_camera * (depth * ray));
      };
      std::vector<cv::Point2f> from, to, back, template_from, template_to;
      std::vector<int> which, template_which;
      // A part's pose needs only some of its points: at most flow_points_per_part of them per camera are flowed
      // (in query order, which is farthest-point order for sampled queries, so spread over the part).
      std::vector<int> flowed(parts.size(), 0);
      for (int i = 0; i < n; ++i) {
        if (!vis(c, t, i) || held_static[i]) continue;
        if (part_of[i] >= 0 && parts[part_of[i]].body >= 0) continue;  // posed by kinematics
        if (part_of[i] >= 0 && options.flow_points_per_part > 0 &&
            flowed[part_of[i]]++ >= options.flow_points_per_part) {
          continue;
        }
        const Vec3 p = current[c].camera_from_world * position[i];
        const Vec3 ahead = view.camera_from_world * predicted[i];
        if (p.z() <= 0 || ahead.z() <= 0) continue;
        const Eigen::Vector2d px = k.Project(p), guess_px = k.Project(ahead);
        from.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
        to.emplace_back(static_cast<float>(guess_px.x()), static_cast<float>(guess_px.y()));
        which.push_back(i);
        if (options.templates && template_pixel[c][i].x >= 0 && t != query_frame) {
          template_from.push_back(template_pixel[c][i]);
          template_to.push_back(to.back());
          template_which.push_back(i);
        }
      }
      std::vector<cv::Point2f> tracked(n, cv::Point2f(-1e6f, -1e6f));  // frame-to-frame flow results
      if (!from.empty()) {
        std::vector<uchar> status, back_status;
        std::vector<float> error;
        const std::vector<cv::Point2f> guessed = to;
        cv::calcOpticalFlowPyrLK(current[c].grey, view.grey, from, to, status, error, window, options.lk_levels,
                                 criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
        // The backward check starts from the same prediction, reversed: to minus the predicted motion.
        back.resize(to.size());
        for (size_t j = 0; j < to.size(); ++j) back[j] = to[j] - (guessed[j] - from[j]);
        cv::calcOpticalFlowPyrLK(view.grey, current[c].grey, to, back, back_status, error, window, options.lk_levels,
                                 criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
        for (size_t j = 0; j < which.size(); ++j) {
          const double fb = std::hypot(back[j].x - from[j].x, back[j].y - from[j].y);
          if (!status[j] || !back_status[j] || fb > options.max_fb_error_px) {
            ++summary.flow_rejected;
            continue;
          }
          observe(which[j], from[j], to[j]);
          tracked[which[j]] = to[j];
        }
      }
      // Drift control: the same points matched against their query-frame appearance, starting from where the
      // frame-to-frame flow put them (else the prediction); a match may move the point by at most
      // max_template_shift_px — a correction of drift, not a jump to another period of a repetitive texture.
      if (!template_from.empty()) {
        std::vector<uchar> status;
        std::vector<float> error;
        for (size_t j = 0; j < template_which.size(); ++j) {
          if (tracked[template_which[j]].x > -1e5f) template_to[j] = tracked[template_which[j]];
        }
        const std::vector<cv::Point2f> start = template_to;
        cv::calcOpticalFlowPyrLK(template_image[c], view.grey, template_from, template_to, status, error, window,
                                 options.lk_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
        for (size_t j = 0; j < template_which.size(); ++j) {
          if (!status[j] || error[j] > options.max_template_error ||
              std::hypot(template_to[j].x - start[j].x, template_to[j].y - start[j].y) >
                  options.max_template_shift_px) {
            ++summary.template_rejected;
            continue;
          }
          ++summary.template_matched;
          const int i = template_which[j];
          observe(i, cv::Point2f(-1e6f, -1e6f), template_to[j]);
        }
      }
    }
    // Rigid parts: one robust pose per part from all its observations, refined against the part's depth.
    const std::vector<RegistrationView> registration = registration_views(upcoming);
    std::vector<Eigen::Isometry3d> body_poses;
    if (kinematics) {
      std::vector<int> posed;
      for (int body : kinematic_bodies) posed.push_back(std::max(body, 0));
      body_poses = kinematics->Poses(episode.frames[next], posed);
    }
    for (size_t p = 0; p < parts.size(); ++p) {
      Part& part = parts[p];
      if (part.body >= 0) {
        part.previous = part.pose;
        part.pose = body_poses[p] * part.body_at_query.inverse();
        ++summary.kinematic_part_frames;
        continue;
      }
      std::vector<Vec3> from, to;
      for (int i : part.members) {
        for (const Vec3& w : observed_world[i]) {
          from.push_back(query[i]);
          to.push_back(w);
        }
      }
      part.previous = part.pose;
      Eigen::Isometry3d start = guess[p];
      std::vector<Vec3> inlier_from, inlier_to;
      if (!from.empty()) {
        RobustFit fit = FitRigidRobust(from, to, guess[p], options.part_inlier_m, options.min_part_spread_m);
        start = fit.pose;
        if (!fit.rotation) ++summary.part_fits_translation;
        inlier_from = std::move(fit.inlier_from);
        inlier_to = std::move(fit.inlier_to);
      }
      const Refinement refined = RefinePartPose(start, inlier_from, inlier_to, part.model, part.mask_value,
                                                registration, options.part_inlier_m, options.surface_max_distance_m,
                                                options.surface_iterations);
      Eigen::Isometry3d pose = refined.pose;
      bool found = !inlier_from.empty() || refined.surface_matches > 0;
      // Lost: the part's masked depth is there but the posed model mostly lands elsewhere (surfaces the model
      // never saw do not count against it); re-find it.
      const double gate_m = options.surface_max_distance_m / 2, margin_m = options.surface_max_distance_m;
      const Agreement agreement = part.model.point.empty()
                                      ? Agreement{}
                                      : SurfaceAgreement(pose, part.model, part.mask_value, registration, gate_m,
                                                         margin_m);
      std::vector<Vec3> data;
      if (!part.model.point.empty() && (agreement.predicted < 10 || agreement.ratio() < 0.5)) {
        Random data_random{options.seed + 0x51ed27ULL * static_cast<uint64_t>(next + 1) + 0x9e37ULL * p};
        data = PartData(registration, part.mask_value, options.surface_points, &data_random);
      }
      if (static_cast<int>(data.size()) >= 20) {
        // Candidates: ICP from the prediction and from the data's centroid, each refined; the one with the most
        // agreeing surface, if clearly better.
        Agreement best = agreement;
        for (const Eigen::Isometry3d& from_pose : {guess[p], pose}) {
          for (bool centre : {false, true}) {
            const Eigen::Isometry3d relocalised = RelocalisePart(from_pose, data, part.model.point, 20, centre);
            const Refinement again = RefinePartPose(relocalised, {}, {}, part.model, part.mask_value, registration,
                                                    options.part_inlier_m, options.surface_max_distance_m,
                                                    options.surface_iterations);
            const Agreement candidate =
                SurfaceAgreement(again.pose, part.model, part.mask_value, registration, gate_m, margin_m);
            if (candidate.consistent > 1.1 * best.consistent + 5 && candidate.ratio() >= 0.5) {
              best = candidate;
              pose = again.pose;
              found = true;
            }
          }
        }
        if (best.consistent > agreement.consistent) ++summary.part_relocalised;
      }
      if (!found) {
        ++summary.part_frames_held;
        continue;
      }
      part.pose = pose;
      ++summary.part_fits_rigid;
    }
    // Points tracked alone: the mean of their observations, local rigidity, then neighbours for the unseen.
    std::vector<Vec3> updated = position;
    std::vector<bool> seen(n, false);
    for (int i = 0; i < n; ++i) {
      if (held_static[i]) {
        seen[i] = true;
      } else if (part_of[i] >= 0) {
        updated[i] = parts[part_of[i]].pose * query[i];
        seen[i] = true;
      } else if (!observed_world[i].empty()) {
        Vec3 sum = Vec3::Zero();
        for (const Vec3& w : observed_world[i]) sum += w;
        updated[i] = sum / static_cast<double>(observed_world[i].size());
        seen[i] = true;
      }
    }
    // Local rigidity: a point whose own update disagrees with the rigid motion of its seen neighbours by more
    // than rigidity_tolerance_m has slipped or been dragged; it takes its neighbours' motion instead.
    if (options.rigidity_tolerance_m > 0) {
      std::vector<Vec3> consensus = updated;
      for (int i = 0; i < n; ++i) {
        if (!seen[i] || held_static[i] || part_of[i] >= 0) continue;
        std::vector<Vec3> from, to;
        for (int j : neighbours[i]) {
          if (seen[j]) {
            from.push_back(position[j]);
            to.push_back(updated[j]);
          }
        }
        if (from.size() < 4) continue;
        const Vec3 fitted = FitRigid(from, to) * position[i];
        if ((fitted - updated[i]).norm() > options.rigidity_tolerance_m) {
          consensus[i] = fitted;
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
    // Visibility in every camera from the new positions: this is also how a point is re-acquired after an
    // occlusion or after leaving the image.
    for (int c = 0; c < num_cameras; ++c) {
      for (int i = 0; i < n; ++i) {
        const int verdict = visible_in(c, upcoming[c], position[i], normal_of(i), segment[i]);
        vis(c, next, i) = verdict < 0 ? vis(c, t, i) : static_cast<uint8_t>(verdict);
        if (vis(c, next, i) && !vis(c, t, i) && !held_static[i]) ++summary.reacquired;
      }
    }
    for (int i = 0; i < n; ++i) tracks.point(next, i) = position[i].cast<float>();
    current = std::move(upcoming);
  };

  ProgressStart(progress, query_frame == 0 ? std::string("track") : "track from frame " + std::to_string(query_frame),
                num_frames - 1);
  std::vector<View> current = views;
  for (int t = query_frame; t + 1 < num_frames; ++t) {
    step(t, t + 1, current);
    ProgressAdvance(progress);
  }
  position = query;
  std::fill(velocity.begin(), velocity.end(), Vec3::Zero());
  for (Part& part : parts) part.pose = part.previous = Eigen::Isometry3d::Identity();
  current = std::move(views);
  for (int t = query_frame; t > 0; --t) {
    step(t, t - 1, current);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);

  return result;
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
    for (size_t i = 0; i < pairs; ++i) seen += tracks.visible_per_camera[c * pairs + i];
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

std::vector<PixelQuery> ReadPixelQueries(const std::string& path) {
  std::vector<PixelQuery> pixel_queries;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = path + ":" + std::to_string(line_number);
    const size_t comma = line.find(',');
    if (comma == std::string::npos) {
      throw InputError(where, "row", "camera,frame,u,v (camera name, frame index, pixel x, pixel y)", line);
    }
    PixelQuery query;
    query.camera = Trim(line.substr(0, comma));
    if (query.camera == "camera") return;  // the header row
    const std::vector<double> numbers = ParseNumbers(path, line_number, line.substr(comma + 1));
    if (numbers.size() != 3 || numbers[0] != std::floor(numbers[0])) {
      throw InputError(where, "row", "camera,frame,u,v with an integer frame", line);
    }
    query.frame = static_cast<int>(numbers[0]);
    query.u = numbers[1];
    query.v = numbers[2];
    pixel_queries.push_back(query);
  });
  if (pixel_queries.empty()) throw InputError(path, "rows", "at least one camera,frame,u,v row", "none");
  return pixel_queries;
}

Tracks PixelQueriesToTracks(const Episode& episode, const std::vector<PixelQuery>& pixel_queries,
                            const std::string& source) {
  const std::map<int, MaskValue> mask_values = ReadMaskValues(episode);
  Tracks tracks = Tracks::Zeros(episode.num_frames(), static_cast<int>(pixel_queries.size()));
  std::map<std::pair<int, int>, RgbdFrame> frames;  // decoded once per (camera, frame)
  for (size_t n = 0; n < pixel_queries.size(); ++n) {
    const PixelQuery& q = pixel_queries[n];
    const std::string where = source + ": query " + std::to_string(n + 1);
    int camera = -1;
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (episode.rig.cameras[c].name == q.camera) camera = c;
    }
    if (camera < 0) throw InputError(where, "camera", "a camera of the episode's rig", "'" + q.camera + "'");
    if (q.frame < 0 || q.frame >= episode.num_frames()) {
      throw InputError(where, "frame", "a frame index in [0, " + std::to_string(episode.num_frames()) + ")",
                       std::to_string(q.frame));
    }
    const RigCamera& rig_camera = episode.rig.cameras[camera];
    const CameraIntrinsics& k = rig_camera.intrinsics;
    const int u = static_cast<int>(std::lround(q.u)), v = static_cast<int>(std::lround(q.v));
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) {
      throw InputError(where, "u, v",
                       "a pixel inside the " + std::to_string(k.width) + " x " + std::to_string(k.height) +
                           " image of camera '" + q.camera + "'",
                       "(" + std::to_string(q.u) + ", " + std::to_string(q.v) + ")");
    }
    auto [it, inserted] = frames.try_emplace({camera, q.frame});
    if (inserted) it->second = LoadFrame(episode, camera, q.frame);
    const RgbdFrame& frame = it->second;
    const double z = frame.depth.at(u, v) * rig_camera.depth_scale_m;
    Vec3 ray;
    if (z <= 0 || !k.PixelToRay(Eigen::Vector2d(q.u, q.v), &ray)) {
      throw InputError(episode.files[camera][q.frame].depth, "depth at (" + std::to_string(u) + ", " +
                                                                 std::to_string(v) + ")",
                       "a valid depth for " + where, "no depth");
    }
    const Vec3 world = rig_camera.WorldFromCamera(episode.frames[q.frame]) * (z * ray);
    for (int t = 0; t < tracks.num_frames; ++t) tracks.point(t, static_cast<int>(n)) = world.cast<float>();
    tracks.query_frame[n] = q.frame;
    const int m = frame.mask.data.empty() ? -1 : frame.mask.data[static_cast<size_t>(v) * frame.mask.width + u];
    if (m == 0) {
      tracks.label[n] = static_cast<uint8_t>(PointLabel::kBackground);
    } else if (m > 0) {
      tracks.label[n] = static_cast<uint8_t>(LabelOf(mask_values, m));
    }
  }
  return tracks;
}

TrackerResult RunTrack(const Episode& episode, const TrackerOptions& options, const Tracks* queries,
                       Progress* progress) {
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
  EpisodeContext context;
  for (const RigCamera& camera : episode.rig.cameras) context.rays.push_back(RayTable::Compute(camera.intrinsics));
  context.mask_values = ReadMaskValues(episode);
  TrackerResult result;
  std::vector<std::pair<std::vector<int>, Tracks>> groups;
  for (const auto& [frame, indices] : by_frame) {
    if (indices.empty()) continue;
    const Tracks subset = queries != nullptr ? SelectPoints(*queries, indices) : Tracks{};
    TrackerResult group = TrackFromFrame(episode, options, context, frame, static_cast<int>(indices.size()),
                                         queries != nullptr ? &subset : nullptr, progress);
    TrackerSummary& s = result.summary;
    const TrackerSummary& g = group.summary;
    s.foreground_points += g.foreground_points;
    s.flow_rejected += g.flow_rejected;
    s.occluded += g.occluded;
    s.slipped += g.slipped;
    s.reacquired += g.reacquired;
    s.propagated += g.propagated;
    s.rigidity_corrected += g.rigidity_corrected;
    s.parts = std::max(s.parts, g.parts);
    s.kinematic_parts = std::max(s.kinematic_parts, g.kinematic_parts);
    s.kinematic_part_frames += g.kinematic_part_frames;
    s.joined_parts += g.joined_parts;
    s.part_fits_rigid += g.part_fits_rigid;
    s.part_fits_translation += g.part_fits_translation;
    s.part_relocalised += g.part_relocalised;
    s.part_frames_held += g.part_frames_held;
    s.template_matched += g.template_matched;
    s.template_rejected += g.template_rejected;
    s.off_segment += g.off_segment;
    s.depth_noise_at_1m_m = g.depth_noise_at_1m_m;
    s.query_frames.push_back(frame);
    groups.emplace_back(indices, std::move(group.tracks));
  }
  // Merge: every group's points back in their place (sampled groups may come out smaller than asked).
  int total = 0;
  for (const auto& [indices, tracks] : groups) total += tracks.num_points;
  Tracks& merged = result.tracks;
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
          const uint8_t seen = tracks.visible_per_camera[(c * num_frames + t) * tracks.num_points + j];
          merged.visible_per_camera[(c * num_frames + t) * total + to] = seen;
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
