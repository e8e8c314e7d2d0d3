#include "tracks/tracker/part_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "tracks/tracker/normals.h"

namespace p4d::tracker {
namespace {

constexpr int kRobustRounds = 4;          // FitRigidRobust: inlier selection and refit rounds
constexpr double kInlierMedians = 3;      // ... inliers lie within this many median residuals (or the floor)
// RefinePartPose: the association gate starts at kCoarseGate x max_distance_m and shrinks to it half-way.
constexpr double kCoarseGate = 3.0;
constexpr double kDampingAbsolute = 1e-9;  // Levenberg damping added to the normal equations' diagonal ...
constexpr double kDampingRelative = 1e-6;  // ... plus this share of their trace
constexpr double kConvergedStep = 1e-7;    // a step (rad and m) this small ends the iterations
constexpr int kIcpKeptTenths = 7;          // RelocalisePart: the closest 70 % of the data pairs are kept
constexpr size_t kMinFitPairs = 3;         // a rigid fit needs this many pairs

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

}  // namespace

Eigen::Isometry3d FitRigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  const Eigen::Map<const Eigen::Matrix3Xd> source(from.front().data(), 3, static_cast<Eigen::Index>(from.size()));
  const Eigen::Map<const Eigen::Matrix3Xd> target(to.front().data(), 3, static_cast<Eigen::Index>(to.size()));
  return Eigen::Isometry3d(Eigen::umeyama(source, target, false));
}

RobustFit FitRigidRobust(const std::vector<Vec3>& from, const std::vector<Vec3>& to, const Eigen::Isometry3d& guess,
                         double floor_m, double min_spread_m) {
  RobustFit fit;
  fit.pose = guess;
  std::vector<double> residual(from.size());
  std::vector<Vec3> in_from, in_to;
  for (int round = 0; round < kRobustRounds; ++round) {
    for (size_t k = 0; k < from.size(); ++k) residual[k] = (fit.pose * from[k] - to[k]).norm();
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double threshold = std::max(floor_m, kInlierMedians * sorted[sorted.size() / 2]);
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
    fit.rotation = in_from.size() >= kMinFitPairs && eigen.eigenvalues()[1] > min_spread_m * min_spread_m;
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

std::map<int, PartModel> BuildPartModels(const std::vector<RegistrationView>& views, const std::set<int>& values,
                                         double edge_jump_rel, const DepthNoise& noise, int max_points, Random* random) {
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
        if (IsClean(noise)) {
          // Clean depth: the difference normal of the pixel and its right and lower neighbours.
          if (!LiftPixel(r, u + 1, v, &right) || !LiftPixel(r, u, v + 1, &down)) continue;
          normal = (right - p).cross(down - p);
          if (normal.norm() <= 0) continue;
          normal.normalize();
          if (normal.dot(p - view.world_from_camera.translation()) > 0) normal = -normal;
        } else if (!PlaneNormal(r, u, v, kPlaneHalfWindowPx, kPlaneBand_m,
                                kNormalTolerance_m + kNoiseSigmas * noise.Sigma(z), m, &normal)) {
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
    const double gate_m =
        max_distance_m * std::max(1.0, kCoarseGate - 2 * (kCoarseGate - 1) * iteration / std::max(1, iterations));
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
    h.diagonal().array() += kDampingAbsolute + kDampingRelative * h.trace();
    const Eigen::Matrix<double, 6, 1> x = h.ldlt().solve(-g);
    if (!x.allFinite()) return result;
    const Vec3 omega = x.head<3>();
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    const double angle = omega.norm();
    if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    delta.translation() = centre + x.tail<3>() - delta.linear() * centre;
    result.pose = delta * pose;
    if (x.norm() < kConvergedStep) break;
  }
  return result;
}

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
    const size_t keep = std::max<size_t>(kMinFitPairs, order.size() * kIcpKeptTenths / 10);
    std::nth_element(order.begin(), order.begin() + std::min(keep, order.size()) - 1, order.end(),
                     [&](size_t a, size_t b) { return nearest[a].first < nearest[b].first; });
    std::vector<Vec3> from, to;
    for (size_t k = 0; k < std::min(keep, order.size()); ++k) {
      from.push_back(model[nearest[order[k]].second]);
      to.push_back(data[order[k]]);
    }
    if (from.size() < kMinFitPairs) break;
    current = FitRigid(from, to);
  }
  return current;
}

}  // namespace p4d::tracker
