#include "tracks/tracker/normals.h"

#include <Eigen/Eigenvalues>

namespace p4d::tracker {
namespace {

constexpr int kPlaneMinShareTenths = 6;  // PlaneNormal: at least 60 % of the window takes part
constexpr int kMinOnPlane = 7;           // SurfaceNormal: of the 3 x 3 points, this many on the plane

}  // namespace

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
  if (count < 3 || count * 10 < window * kPlaneMinShareTenths) return false;
  const Vec3 mean = sum / count;
  const Eigen::Matrix3d covariance = outer / count - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  if (eigen.eigenvalues()[0] > tol_m * tol_m) return false;
  *normal = eigen.eigenvectors().col(0).normalized();
  if (normal->dot(centre - view.world_from_camera.translation()) > 0) *normal = -*normal;
  return true;
}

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
  if (best < kMinOnPlane) return false;
  if (normal->dot(centre - view.world_from_camera.translation()) > 0) *normal = -*normal;
  return true;
}

}  // namespace p4d::tracker
