#include "geometry/synthetic/synthetic_scene.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/random.h"
#include "geometry/frame_name.h"

namespace p4d {
namespace fs = std::filesystem;
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
// The table top: z = 0, |x| <= kTableHalfX, |y| <= kTableHalfY, metres. Beyond it there is nothing (depth 0).
constexpr double kTableHalfX = 0.6;
constexpr double kTableHalfY = 0.45;

uint64_t Hash(int64_t i, int64_t j, uint64_t seed) {
  Random r{seed ^ (static_cast<uint64_t>(i) * 0x9E3779B1ull) ^ (static_cast<uint64_t>(j) * 0x85EBCA77C2B2AE63ull)};
  return r.Next();
}

// Smooth value noise in [0, 1] on a lattice of `cell` metres: gives optical flow something to hold on to.
double ValueNoise(double s, double t, double cell, uint64_t seed) {
  const double x = s / cell, y = t / cell;
  const int64_t i = static_cast<int64_t>(std::floor(x)), j = static_cast<int64_t>(std::floor(y));
  const double fx = x - i, fy = y - j;
  auto corner = [&](int64_t a, int64_t b) { return (Hash(a, b, seed) >> 11) * 0x1.0p-53; };
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  const double top = corner(i, j) * (1 - sx) + corner(i + 1, j) * sx;
  const double bottom = corner(i, j + 1) * (1 - sx) + corner(i + 1, j + 1) * sx;
  return top * (1 - sy) + bottom * sy;
}

std::array<uint8_t, 3> Texture(double s, double t, const Eigen::Vector3d& tint, uint64_t seed) {
  const double fine = ValueNoise(s, t, 0.006, seed), coarse = ValueNoise(s, t, 0.03, seed + 1);
  const bool checker = (static_cast<int64_t>(std::floor(s / 0.04)) + static_cast<int64_t>(std::floor(t / 0.04))) & 1;
  const double shade = 0.35 + 0.35 * fine + 0.2 * coarse + (checker ? 0.1 : 0.0);
  std::array<uint8_t, 3> rgb;
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<uint8_t>(std::clamp(255.0 * shade * tint[c], 0.0, 255.0));
  return rgb;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear() << x, y, z;
  world_from_camera.translation() = eye;
  return world_from_camera;
}

enum Body { kTable = 0, kBox = 1, kSphere = 2, kNone = 255 };

struct Hit {
  double distance = kInf;  // along the unit ray, metres
  Body body = kNone;
  Eigen::Vector3d point_in_body = Eigen::Vector3d::Zero();  // hit point in the body frame
  int face = -1;                                           // box face 0..5
};

}  // namespace

struct SyntheticScene::Impl {
  SyntheticSceneOptions options;
  Rig rig;
  std::vector<RayTable> rays;
  const Eigen::Vector3d box_half_extent_m{0.06, 0.04, 0.05};
  const double sphere_radius_m = 0.04;

  // world_from_body of each moving body at a frame; the table is the world frame itself.
  Eigen::Isometry3d WorldFromBody(Body body, int frame) const {
    const double phase = options.num_frames > 1 ? static_cast<double>(frame) / (options.num_frames - 1) : 0.0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (body == kBox) {
      pose.translation() = Eigen::Vector3d(-0.12 + 0.24 * phase, 0.04 * std::sin(kPi * phase), box_half_extent_m.z());
      pose.linear() = Eigen::AngleAxisd(kPi / 3 * phase, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else if (body == kSphere) {
      pose.translation() = Eigen::Vector3d(0.12 * std::cos(kPi * phase), -0.14, 0.16 + 0.05 * std::sin(2 * kPi * phase));
      pose.linear() = Eigen::AngleAxisd(kPi / 2 * phase, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    }
    return pose;
  }

  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, int frame) const {
    Hit best;
    if (direction.z() < -1e-12) {
      const double distance = -origin.z() / direction.z();
      const Eigen::Vector3d on_plane = origin + distance * direction;
      if (distance > 0 && std::abs(on_plane.x()) <= kTableHalfX && std::abs(on_plane.y()) <= kTableHalfY) {
        best.distance = distance;
        best.body = kTable;
        best.point_in_body = origin + distance * direction;
      }
    }
    {  // Box: slab test in the box frame.
      const Eigen::Isometry3d body_from_world = WorldFromBody(kBox, frame).inverse();
      const Eigen::Vector3d o = body_from_world * origin, d = body_from_world.linear() * direction;
      double near = -kInf, far = kInf;
      int near_face = -1;
      for (int axis = 0; axis < 3; ++axis) {
        if (std::abs(d[axis]) < 1e-15) {
          if (std::abs(o[axis]) > box_half_extent_m[axis]) near = kInf;
          continue;
        }
        double t0 = (-box_half_extent_m[axis] - o[axis]) / d[axis], t1 = (box_half_extent_m[axis] - o[axis]) / d[axis];
        int face0 = 2 * axis, face1 = 2 * axis + 1;  // face 2a: -axis side, 2a+1: +axis side
        if (t0 > t1) {
          std::swap(t0, t1);
          std::swap(face0, face1);
        }
        if (t0 > near) {
          near = t0;
          near_face = face0;
        }
        far = std::min(far, t1);
      }
      if (near <= far && near > 0 && near < best.distance) {
        best.distance = near;
        best.body = kBox;
        best.point_in_body = o + near * d;
        best.face = near_face;
      }
    }
    {  // Sphere.
      const Eigen::Isometry3d body_from_world = WorldFromBody(kSphere, frame).inverse();
      const Eigen::Vector3d o = body_from_world * origin, d = body_from_world.linear() * direction;
      const double b = o.dot(d), c = o.squaredNorm() - sphere_radius_m * sphere_radius_m;
      const double discriminant = b * b - c;
      if (discriminant >= 0) {
        const double distance = -b - std::sqrt(discriminant);
        if (distance > 0 && distance < best.distance) {
          best.distance = distance;
          best.body = kSphere;
          best.point_in_body = o + distance * d;
        }
      }
    }
    return best;
  }

  bool UnderBox(const Eigen::Vector3d& point_in_world, int frame) const {
    const Eigen::Vector3d p = WorldFromBody(kBox, frame).inverse() * point_in_world;
    return std::abs(p.x()) <= box_half_extent_m.x() && std::abs(p.y()) <= box_half_extent_m.y();
  }

  std::array<uint8_t, 3> Shade(const Hit& hit) const {
    const Eigen::Vector3d& p = hit.point_in_body;
    switch (hit.body) {
      case kTable: return Texture(p.x(), p.y(), {0.95, 0.85, 0.7}, options.seed);
      case kBox: {
        const int axis = hit.face / 2;
        const double s = p[(axis + 1) % 3], t = p[(axis + 2) % 3];
        return Texture(s + 0.3 * hit.face, t, {0.4, 0.55, 1.0}, options.seed + 7);
      }
      case kSphere: {
        const double longitude = std::atan2(p.y(), p.x()), latitude = std::asin(std::clamp(p.z() / sphere_radius_m, -1.0, 1.0));
        return Texture(longitude * sphere_radius_m, latitude * sphere_radius_m, {1.0, 0.45, 0.35}, options.seed + 13);
      }
      case kNone: break;
    }
    return {0, 0, 0};
  }
};

SyntheticScene::SyntheticScene(const SyntheticSceneOptions& options) : impl_(new Impl) {
  options.Check();
  impl_->options = options;
  const Eigen::Vector3d target(0, 0, 0.06);
  const Eigen::Vector3d eyes[3] = {{0.5, -0.36, 0.42}, {-0.42, -0.4, 0.45}, {0.03, 0.52, 0.5}};
  const double fx = options.width / 2.0 / std::tan(options.fov_x_deg / 2 * kPi / 180);
  for (int c = 0; c < options.num_cameras; ++c) {
    RigCamera camera;
    camera.name = "cam" + std::to_string(c);
    camera.intrinsics.width = options.width;
    camera.intrinsics.height = options.height;
    camera.intrinsics.fx = fx;
    camera.intrinsics.fy = fx * 1.001;
    camera.intrinsics.cx = (options.width - 1) / 2.0 + 1.5;
    camera.intrinsics.cy = (options.height - 1) / 2.0 - 1.0;
    if (c == 1) {
      camera.intrinsics.distortion_model = DistortionModel::kOpenCv;
      camera.intrinsics.distortion = {-0.12, 0.05, 0.0008, -0.0005, 0.0};
    }
    camera.depth_scale_m = options.depth_scale_m;
    camera.static_world_from_camera = LookAt(eyes[c], target);
    impl_->rays.push_back(RayTable::Compute(camera.intrinsics));
    impl_->rig.cameras.push_back(camera);
  }
}

SyntheticScene::~SyntheticScene() = default;

const Rig& SyntheticScene::rig() const { return impl_->rig; }
int SyntheticScene::num_frames() const { return impl_->options.num_frames; }

RgbdFrame SyntheticScene::Render(int camera, int frame) const {
  P4D_CHECK(camera >= 0 && camera < static_cast<int>(impl_->rig.cameras.size()), "camera out of range");
  const RigCamera& rig_camera = impl_->rig.cameras[camera];
  const RayTable& rays = impl_->rays[camera];
  const Eigen::Isometry3d world_from_camera = *rig_camera.static_world_from_camera;
  const int width = rays.width, height = rays.height;
  RgbdFrame result;
  result.depth = {width, height, std::vector<uint16_t>(static_cast<size_t>(width) * height, 0)};
  result.color = {width, height, std::vector<uint8_t>(static_cast<size_t>(3) * width * height, 0)};
  result.mask = {width, height, std::vector<uint16_t>(static_cast<size_t>(width) * height, 0)};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t index = static_cast<size_t>(v) * width + u;
      const double rx = rays.x(u, v), ry = rays.y(u, v);
      if (std::isnan(rx)) continue;
      const Eigen::Vector3d ray_in_camera(rx, ry, 1.0);
      const Eigen::Vector3d direction = world_from_camera.linear() * ray_in_camera.normalized();
      const Hit hit = impl_->Cast(world_from_camera.translation(), direction, frame);
      if (hit.body == kNone) continue;
      const double z = hit.distance / ray_in_camera.norm();  // z-depth = range / |ray with unit z|
      const double units = std::round(z / rig_camera.depth_scale_m);
      if (units >= 1 && units <= 65535) result.depth.data[index] = static_cast<uint16_t>(units);
      const std::array<uint8_t, 3> rgb = impl_->Shade(hit);
      std::copy(rgb.begin(), rgb.end(), result.color.rgb.begin() + 3 * index);
      result.mask.data[index] = static_cast<uint16_t>(hit.body);
    }
  }
  return result;
}

double SyntheticScene::DistanceToSurface(const Eigen::Vector3d& point_in_world, int frame) const {
  const Eigen::Vector2d outside_table(std::max(std::abs(point_in_world.x()) - kTableHalfX, 0.0),
                                      std::max(std::abs(point_in_world.y()) - kTableHalfY, 0.0));
  double best = std::hypot(point_in_world.z(), outside_table.norm());  // table
  {
    const Eigen::Vector3d p = impl_->WorldFromBody(kBox, frame).inverse() * point_in_world;
    const Eigen::Vector3d q = p.cwiseAbs() - impl_->box_half_extent_m;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = std::min(q.maxCoeff(), 0.0);
    best = std::min(best, std::abs(outside + inside));
  }
  {
    const Eigen::Vector3d p = impl_->WorldFromBody(kSphere, frame).inverse() * point_in_world;
    best = std::min(best, std::abs(p.norm() - impl_->sphere_radius_m));
  }
  return best;
}

void SyntheticScene::GroundTruth(std::vector<float>* points, std::vector<uint8_t>* visible_per_camera,
                                 std::vector<uint8_t>* labels) const {
  const int n_points = impl_->options.num_track_points, n_frames = num_frames();
  const int n_cameras = static_cast<int>(impl_->rig.cameras.size());
  Random random{impl_->options.seed * 0x2545F4914F6CDD1Dull + 1};
  // Sample at frame 0, in body coordinates: 40 % table, 30 % box (five faces above the table), 30 % sphere.
  std::vector<std::pair<Body, Eigen::Vector3d>> samples;
  const Eigen::Vector3d& h = impl_->box_half_extent_m;
  for (int i = 0; i < n_points; ++i) {
    const double which = static_cast<double>(i) / std::max(1, n_points);
    if (which < 0.4) {
      // Table points around the workspace; the box footprint at frame 0 is excluded (under the box).
      Eigen::Vector3d p;
      do {
        p = Eigen::Vector3d(-0.35 + 0.7 * random.Uniform(), -0.35 + 0.7 * random.Uniform(), 0.0);
      } while (impl_->UnderBox(p, 0));
      samples.push_back({kTable, p});
    } else if (which < 0.7) {
      // Area-weighted over faces +x, -x, +y, -y, +z (face index 2a+1 is the + side of axis a).
      const double areas[5] = {h.y() * h.z(), h.y() * h.z(), h.x() * h.z(), h.x() * h.z(), h.x() * h.y()};
      const int faces[5] = {1, 0, 3, 2, 5};
      double pick = random.Uniform() * (areas[0] + areas[1] + areas[2] + areas[3] + areas[4]);
      int k = 0;
      while (k < 4 && pick > areas[k]) pick -= areas[k++];
      const int axis = faces[k] / 2;
      Eigen::Vector3d p(h.x() * (2 * random.Uniform() - 1), h.y() * (2 * random.Uniform() - 1),
                        h.z() * (2 * random.Uniform() - 1));
      p[axis] = (faces[k] % 2 ? 1 : -1) * h[axis];
      samples.push_back({kBox, p});
    } else {
      const double z = 2 * random.Uniform() - 1, angle = 2 * kPi * random.Uniform();
      const double r = std::sqrt(1 - z * z);
      samples.push_back({kSphere, impl_->sphere_radius_m * Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z)});
    }
  }
  points->assign(static_cast<size_t>(3) * n_frames * n_points, 0.0f);
  visible_per_camera->assign(static_cast<size_t>(n_cameras) * n_frames * n_points, 0);
  labels->resize(n_points);
  for (int n = 0; n < n_points; ++n) {
    (*labels)[n] = samples[n].first == kTable ? 1 : samples[n].first == kSphere ? 2 : 3;  // PointLabel codes
  }
  for (int t = 0; t < n_frames; ++t) {
    for (int n = 0; n < n_points; ++n) {
      const Eigen::Vector3d point = impl_->WorldFromBody(samples[n].first, t) * samples[n].second;
      float* out = points->data() + 3 * (static_cast<size_t>(t) * n_points + n);
      out[0] = static_cast<float>(point.x());
      out[1] = static_cast<float>(point.y());
      out[2] = static_cast<float>(point.z());
      for (int c = 0; c < n_cameras; ++c) {
        const RigCamera& camera = impl_->rig.cameras[c];
        const Eigen::Vector3d in_camera = camera.static_world_from_camera->inverse() * point;
        if (in_camera.z() <= 0) continue;
        const Eigen::Vector2d pixel = camera.intrinsics.Project(in_camera);
        if (pixel.x() < -0.5 || pixel.y() < -0.5 || pixel.x() > camera.intrinsics.width - 0.5 ||
            pixel.y() > camera.intrinsics.height - 0.5) {
          continue;
        }
        const Eigen::Vector3d eye = camera.static_world_from_camera->translation();
        const double range = (point - eye).norm();
        const Hit hit = impl_->Cast(eye, (point - eye) / range, t);
        if (hit.distance > range - 1e-6) {
          (*visible_per_camera)[(static_cast<size_t>(c) * n_frames + t) * n_points + n] = 1;
        }
      }
    }
  }
}

void WriteSyntheticEpisode(const SyntheticScene& scene, const std::string& folder, Progress* progress,
                           int png_compression) {
  fs::create_directories(folder);
  const Rig& rig = scene.rig();
  ProgressStart(progress, "render", static_cast<int64_t>(scene.num_frames()) * rig.cameras.size());
  std::ostringstream timestamps;
  timestamps.precision(17);
  timestamps << "# frame seconds\n";
  for (int t = 0; t < scene.num_frames(); ++t) timestamps << t << ' ' << t / 30.0 << '\n';
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const fs::path camera_folder = fs::path(folder) / rig.cameras[c].name;
    for (const char* kind : {"rgb", "depth", "mask"}) fs::create_directories(camera_folder / kind);
    for (int t = 0; t < scene.num_frames(); ++t) {
      const std::string name = FrameFileName(t);
      // Resuming an interrupted run: images are written atomically, so an existing one is complete.
      if (fs::exists(camera_folder / "rgb" / name) && fs::exists(camera_folder / "depth" / name) &&
          fs::exists(camera_folder / "mask" / name)) {
        ProgressAdvance(progress);
        continue;
      }
      const RgbdFrame frame = scene.Render(static_cast<int>(c), t);
      SaveColorPng(frame.color, (camera_folder / "rgb" / name).string(), png_compression);
      SaveDepthPng(frame.depth, (camera_folder / "depth" / name).string(), png_compression);
      SaveLabelPng(frame.mask, (camera_folder / "mask" / name).string(), png_compression);
      ProgressAdvance(progress);
    }
  }
  ProgressFinish(progress);
  WriteFileAtomically((fs::path(folder) / "timestamps.txt").string(), timestamps.str());
  WriteRig(rig, (fs::path(folder) / "rig.yaml").string());  // last: a folder with rig.yaml is complete
}

}  // namespace p4d
