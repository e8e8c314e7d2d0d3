#include "tracks/sim/sim_tracks.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "geometry/farthest_points.h"
#include "tracks/sim/sim_internal.h"

namespace p4d {

std::vector<int> SimFrameOptions::StateIndices(int num_states) const {
  Check();
  std::vector<int> indices;
  for (int s = first_state; s < num_states; s += state_stride) {
    if (max_frames > 0 && static_cast<int>(indices.size()) >= max_frames) break;
    indices.push_back(s);
  }
  if (indices.empty()) {
    throw InputError("SimFrameOptions.first_state = " + std::to_string(first_state) + " (the sequence has only " +
                     std::to_string(num_states) + " states)");
  }
  return indices;
}

void SimSamplingOptions::Check() const {
  CheckFields(*this, "SimSamplingOptions");
  CheckOption(std::isfinite(cube_side_m), "SimSamplingOptions", "cube_side_m", cube_side_m, "must be finite");
  for (double c : cube_center_m) {
    CheckOption(std::isfinite(c), "SimSamplingOptions", "cube_center_m", c, "must be finite");
  }
  CheckOption(robot_share + object_share + background_share > 0, "SimSamplingOptions", "robot_share",
              robot_share, "the three shares must not all be 0");
}

// The nested structs first, so that a field out of range is named by its own struct; then the fields of its own.
void SimTracksOptions::Check() const {
  frames.Check();
  sampling.Check();
  visibility.Check();
  render.Check();
  CheckFields(*this, "SimTracksOptions");
}

std::vector<PointLabel> BodyLabels(const SimModel& model, const SimLabelOptions& options) {
  const mjModel* m = model.impl().model;
  int robot_root = -1;
  if (!options.robot_root_body.empty()) {
    robot_root = model.FindBody(options.robot_root_body);
    if (robot_root < 0) {
      throw InputError(model.source(), "robot_root_body", "the name of a body of the model",
                       "'" + options.robot_root_body + "'");
    }
  }
  std::vector<PointLabel> labels(m->nbody, PointLabel::kBackground);
  std::vector<bool> movable(m->nbody, false);
  for (int b = 1; b < m->nbody; ++b) {  // parents come before children in MuJoCo's body order
    const int parent = m->body_parentid[b];
    movable[b] = movable[parent] || m->body_jntnum[b] > 0;
    bool robot = labels[parent] == PointLabel::kRobot || b == robot_root;
    const std::string name = model.body_name(b);
    if (!options.robot_prefix.empty() && name.rfind(options.robot_prefix, 0) == 0) robot = true;
    if (robot) {
      labels[b] = PointLabel::kRobot;
    } else if (movable[b]) {
      labels[b] = PointLabel::kObject;
    }
  }
  return labels;
}

namespace {

using Vec3 = Eigen::Vector3d;

struct Triangle {
  int geom;
  int face;
  Vec3 a, b, c;  // in the geom frame
  double area;
};

void AddQuad(int geom, int* face, const Vec3& p00, const Vec3& p10, const Vec3& p11, const Vec3& p01,
             std::vector<Triangle>* out) {
  for (const auto& [a, b, c] : {std::array<Vec3, 3>{p00, p10, p11}, std::array<Vec3, 3>{p00, p11, p01}}) {
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (area > 0) out->push_back({geom, (*face)++, a, b, c, area});
  }
}

// A latitude-longitude patch of a sphere of radius r centred at `centre`, latitudes in [lat0, lat1].
void AddSphereBand(int geom, int* face, double r, const Vec3& centre, double lat0, double lat1, int rings,
                   int segments, std::vector<Triangle>* out) {
  auto at = [&](double lat, double lon) {
    return Vec3(centre + r * Vec3(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat)));
  };
  for (int i = 0; i < rings; ++i) {
    const double la = lat0 + (lat1 - lat0) * i / rings, lb = lat0 + (lat1 - lat0) * (i + 1) / rings;
    for (int j = 0; j < segments; ++j) {
      const double oa = 2 * M_PI * j / segments, ob = 2 * M_PI * (j + 1) / segments;
      AddQuad(geom, face, at(la, oa), at(la, ob), at(lb, ob), at(lb, oa), out);
    }
  }
}

// The geom's surface as triangles in its own frame (meshes exactly; primitives tessellated, then samples are
// projected back onto the exact surface by ProjectToSurface). Height fields are not sampled.
std::vector<Triangle> GeomTriangles(const mjModel* m, int g, double plane_extent_m) {
  std::vector<Triangle> out;
  const mjtNum* size = m->geom_size + 3 * g;
  int face = 0;
  constexpr int kSegments = 24, kRings = 12;
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE: {
      const double hx = size[0] > 0 ? size[0] : plane_extent_m, hy = size[1] > 0 ? size[1] : plane_extent_m;
      AddQuad(g, &face, Vec3(-hx, -hy, 0), Vec3(hx, -hy, 0), Vec3(hx, hy, 0), Vec3(-hx, hy, 0), &out);
      break;
    }
    case mjGEOM_BOX: {
      const Vec3 h(size[0], size[1], size[2]);
      for (int axis = 0; axis < 3; ++axis) {
        for (int sign : {-1, 1}) {
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          auto corner = [&](int su, int sv) {
            Vec3 p;
            p[axis] = sign * h[axis];
            p[u] = su * h[u];
            p[v] = sv * h[v];
            return p;
          };
          AddQuad(g, &face, corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1), &out);
        }
      }
      break;
    }
    case mjGEOM_SPHERE:
    case mjGEOM_ELLIPSOID: {
      AddSphereBand(g, &face, 1.0, Vec3::Zero(), -M_PI / 2, M_PI / 2, kRings, kSegments, &out);
      const Vec3 scale = m->geom_type[g] == mjGEOM_SPHERE ? Vec3::Constant(size[0]) : Vec3(size[0], size[1], size[2]);
      for (Triangle& t : out) {
        t.a = t.a.cwiseProduct(scale);
        t.b = t.b.cwiseProduct(scale);
        t.c = t.c.cwiseProduct(scale);
        t.area = 0.5 * (t.b - t.a).cross(t.c - t.a).norm();
      }
      break;
    }
    case mjGEOM_CYLINDER:
    case mjGEOM_CAPSULE: {
      const double r = size[0], h = size[1];
      for (int j = 0; j < kSegments; ++j) {
        const double oa = 2 * M_PI * j / kSegments, ob = 2 * M_PI * (j + 1) / kSegments;
        const Vec3 ra(r * std::cos(oa), r * std::sin(oa), 0), rb(r * std::cos(ob), r * std::sin(ob), 0);
        AddQuad(g, &face, ra - Vec3(0, 0, h), rb - Vec3(0, 0, h), rb + Vec3(0, 0, h), ra + Vec3(0, 0, h), &out);
      }
      if (m->geom_type[g] == mjGEOM_CYLINDER) {
        for (int sign : {-1, 1}) {
          for (int j = 0; j < kSegments; ++j) {
            const double oa = 2 * M_PI * j / kSegments, ob = 2 * M_PI * (j + 1) / kSegments;
            const Vec3 centre(0, 0, sign * h);
            const Vec3 a = centre + Vec3(r * std::cos(oa), r * std::sin(oa), 0);
            const Vec3 b = centre + Vec3(r * std::cos(ob), r * std::sin(ob), 0);
            const double area = 0.5 * (a - centre).cross(b - centre).norm();
            out.push_back({g, face++, centre, a, b, area});
          }
        }
      } else {
        AddSphereBand(g, &face, r, Vec3(0, 0, h), 0, M_PI / 2, kRings / 2, kSegments, &out);
        AddSphereBand(g, &face, r, Vec3(0, 0, -h), -M_PI / 2, 0, kRings / 2, kSegments, &out);
      }
      break;
    }
    case mjGEOM_MESH: {
      const int mesh = m->geom_dataid[g];
      if (mesh < 0) break;
      const float* vertices = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
      const int* faces = m->mesh_face + 3 * m->mesh_faceadr[mesh];
      for (int f = 0; f < m->mesh_facenum[mesh]; ++f) {
        Vec3 corner[3];
        for (int k = 0; k < 3; ++k) {
          const float* v = vertices + 3 * faces[3 * f + k];
          corner[k] = Vec3(v[0], v[1], v[2]);
        }
        const double area = 0.5 * (corner[1] - corner[0]).cross(corner[2] - corner[0]).norm();
        if (area > 0) out.push_back({g, f, corner[0], corner[1], corner[2], area});
      }
      break;
    }
    default:
      break;
  }
  return out;
}

// Moves a point sampled on a primitive's tessellation onto the primitive's exact surface (geom frame).
Vec3 ProjectToSurface(const mjModel* m, int g, const Vec3& p) {
  const mjtNum* size = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      return p.norm() > 0 ? Vec3(p * (size[0] / p.norm())) : p;
    case mjGEOM_ELLIPSOID: {
      const Vec3 scale(size[0], size[1], size[2]);
      const Vec3 q = p.cwiseQuotient(scale);
      return q.norm() > 0 ? Vec3((q / q.norm()).cwiseProduct(scale)) : p;
    }
    case mjGEOM_CYLINDER: {
      if (std::abs(std::abs(p.z()) - size[1]) < 1e-12) return p;  // a cap
      const double radial = std::hypot(p.x(), p.y());
      return radial > 0 ? Vec3(p.x() * size[0] / radial, p.y() * size[0] / radial, p.z()) : p;
    }
    case mjGEOM_CAPSULE: {
      const double h = size[1], r = size[0];
      if (std::abs(p.z()) <= h) {
        const double radial = std::hypot(p.x(), p.y());
        return radial > 0 ? Vec3(p.x() * r / radial, p.y() * r / radial, p.z()) : p;
      }
      const Vec3 centre(0, 0, p.z() > 0 ? h : -h);
      const Vec3 d = p - centre;
      return d.norm() > 0 ? Vec3(centre + d * (r / d.norm())) : p;
    }
    default:
      return p;
  }
}

// Outward unit normal at a surface point of a geom (geom frame); `face_normal` is the sampled triangle's.
Vec3 SurfaceNormal(const mjModel* m, int g, const Vec3& p, const Vec3& face_normal) {
  const mjtNum* size = m->geom_size + 3 * g;
  Vec3 n = face_normal;
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE:
      return Vec3(0, 0, 1);
    case mjGEOM_SPHERE:
      n = p;
      break;
    case mjGEOM_ELLIPSOID:
      n = p.cwiseQuotient(Vec3(size[0] * size[0], size[1] * size[1], size[2] * size[2]));
      break;
    case mjGEOM_CYLINDER:
      n = std::abs(std::abs(p.z()) - size[1]) < 1e-12 ? Vec3(0, 0, p.z() > 0 ? 1 : -1) : Vec3(p.x(), p.y(), 0);
      break;
    case mjGEOM_CAPSULE:
      n = std::abs(p.z()) <= size[1] ? Vec3(p.x(), p.y(), 0) : Vec3(p - Vec3(0, 0, p.z() > 0 ? size[1] : -size[1]));
      break;
    case mjGEOM_BOX:
      if (n.dot(p) < 0) n = -n;  // tessellation winding is arbitrary; boxes are centred on their frame
      break;
    default:  // meshes: MuJoCo's faces wind counter-clockwise seen from outside
      break;
  }
  return n.norm() > 0 ? Vec3(n.normalized()) : Vec3(0, 0, 1);
}

Vec3 GeomToWorld(const mjData* d, int g, const Vec3& p) {
  const mjtNum* x = d->geom_xpos + 3 * g;
  const mjtNum* r = d->geom_xmat + 9 * g;
  return Vec3(r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + x[0], r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + x[1],
              r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + x[2]);
}

}  // namespace

std::vector<SimSurfacePoint> SampleSurfacePoints(SimModel* model, const std::vector<PointLabel>& body_labels,
                                                 const SimSamplingOptions& options,
                                                 const SimRenderOptions& render_options,
                                                 std::array<double, 4>* area_per_label) {
  options.Check();
  const mjModel* m = model->impl().model;
  const mjData* d = model->impl().data;
  Vec3 centre(options.cube_center_m[0], options.cube_center_m[1], options.cube_center_m[2]);
  if (!options.cube_center_body.empty()) {
    const int body = model->FindBody(options.cube_center_body);
    if (body < 0) {
      throw InputError(model->source(), "cube_center_body", "the name of a body of the model",
                       "'" + options.cube_center_body + "'");
    }
    centre = model->WorldFromBody(body).translation();
  }
  const double half = 0.5 * options.cube_side_m;
  auto inside = [&](const Vec3& p) { return ((p - centre).cwiseAbs().array() <= half).all(); };

  // Triangles per label.
  std::array<std::vector<Triangle>, 4> triangles;
  for (int g = 0; g < m->ngeom; ++g) {
    if (!IsGeomDrawn(*model, g, render_options.geom_groups)) continue;
    const PointLabel label = body_labels[m->geom_bodyid[g]];
    for (Triangle& t : GeomTriangles(m, g, 2 * options.cube_side_m + (GeomToWorld(d, g, Vec3::Zero()) - centre).norm())) {
      triangles[static_cast<int>(label)].push_back(t);
    }
  }
  const double shares[4] = {0, options.background_share, options.robot_share, options.object_share};

  Random random{options.seed};
  std::array<std::vector<SimSurfacePoint>, 4> candidates;
  std::array<std::vector<Vec3>, 4> candidates_in_world;
  std::array<double, 4> areas{};
  for (int label = 1; label < 4; ++label) {
    const std::vector<Triangle>& tris = triangles[label];
    if (tris.empty() || shares[label] <= 0) continue;
    std::vector<double> cumulative(tris.size());
    double total = 0;
    for (size_t i = 0; i < tris.size(); ++i) cumulative[i] = (total += tris[i].area);
    // Enough candidates for every point to come from this label, so that a redistributed quota still has choice.
    const size_t wanted = static_cast<size_t>(options.candidates_per_point) * options.num_points;
    const size_t max_draws = 64 * wanted;
    size_t draws = 0;
    while (candidates[label].size() < wanted && draws < max_draws) {
      ++draws;
      const double pick = random.Uniform() * total;
      const size_t i = std::min<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
                                        tris.size() - 1);
      const Triangle& t = tris[i];
      const double s = std::sqrt(random.Uniform()), r2 = random.Uniform();
      const float b0 = static_cast<float>(1 - s), b1 = static_cast<float>(s * (1 - r2)), b2 = static_cast<float>(s * r2);
      const Vec3 on_patch = static_cast<double>(b0) * t.a + static_cast<double>(b1) * t.b + static_cast<double>(b2) * t.c;
      const Vec3 local = m->geom_type[t.geom] == mjGEOM_MESH ? on_patch : ProjectToSurface(m, t.geom, on_patch);
      const Vec3 world = GeomToWorld(d, t.geom, local);
      if (!inside(world)) continue;
      SimSurfacePoint point;
      point.geom = t.geom;
      point.face = t.face;
      point.barycentric = {b0, b1, b2};
      point.point_in_geom = {local.x(), local.y(), local.z()};
      const Vec3 normal = SurfaceNormal(m, t.geom, local, (t.b - t.a).cross(t.c - t.a));
      point.normal_in_geom = {normal.x(), normal.y(), normal.z()};
      point.label = static_cast<PointLabel>(label);
      candidates[label].push_back(point);
      candidates_in_world[label].push_back(world);
    }
    areas[label] = draws > 0 ? total * candidates[label].size() / draws : 0;
  }
  if (area_per_label != nullptr) *area_per_label = areas;

  // Quotas: shares among labels that have candidates, capped by the candidates available, remainder passed on.
  std::array<int, 4> quota{};
  int remaining = options.num_points;
  for (int round = 0; round < 4 && remaining > 0; ++round) {
    double open_share = 0;
    for (int label = 1; label < 4; ++label) {
      if (quota[label] < static_cast<int>(candidates[label].size())) open_share += shares[label];
    }
    if (open_share <= 0) break;
    int given = 0;
    std::array<int, 4> add{};
    for (int label = 1; label < 4; ++label) {
      if (quota[label] >= static_cast<int>(candidates[label].size())) continue;
      add[label] = static_cast<int>(std::floor(remaining * shares[label] / open_share));
      given += add[label];
    }
    // Rounding leftovers go to the labels in order robot, object, background.
    for (int label : {2, 3, 1}) {
      if (given < remaining && quota[label] + add[label] < static_cast<int>(candidates[label].size()) &&
          shares[label] > 0) {
        ++add[label];
        ++given;
      }
    }
    for (int label = 1; label < 4; ++label) {
      const int capped = std::min<int>(add[label], static_cast<int>(candidates[label].size()) - quota[label]);
      quota[label] += capped;
      remaining -= capped;
    }
  }
  if (remaining == options.num_points) {
    throw InputError(model->source() + ": no drawn surface inside the sampling cube (centre " +
                     std::to_string(centre.x()) + " " + std::to_string(centre.y()) + " " + std::to_string(centre.z()) +
                     ", side " + std::to_string(options.cube_side_m) + " m)");
  }

  std::vector<SimSurfacePoint> points;
  for (int label : {2, 3, 1}) {  // robot, object, background: the order of the tracks
    for (size_t i : FarthestPoints(candidates_in_world[label], quota[label], &random)) {
      points.push_back(candidates[label][i]);
    }
  }
  return points;
}

std::vector<float> SurfacePointsInWorld(const SimModel& model, const std::vector<SimSurfacePoint>& points) {
  const mjData* d = model.impl().data;
  std::vector<float> out(3 * points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i].point_in_geom;
    const Vec3 world = GeomToWorld(d, points[i].geom, Vec3(p[0], p[1], p[2]));
    for (int k = 0; k < 3; ++k) out[3 * i + k] = static_cast<float>(world[k]);
  }
  return out;
}

SimTracksResult RunSimulateTracks(SimModel* model, const SimStateSequence& states, const SimTracksOptions& options,
                                  Progress* progress) {
  options.Check();
  const std::vector<int> state_of_frame = options.frames.StateIndices(states.size());
  const int num_frames = static_cast<int>(state_of_frame.size());
  if (options.sampling.sample_frame >= num_frames) {
    throw InputError("SimSamplingOptions.sample_frame = " + std::to_string(options.sampling.sample_frame) +
                     " (must be < the number of frames, " + std::to_string(num_frames) + ")");
  }
  const std::vector<int> cameras = ResolveCameras(*model, options.cameras);

  SimTracksResult result;
  const std::vector<PointLabel> labels = BodyLabels(*model, options.labels);
  model->SetState(states, state_of_frame[options.sampling.sample_frame]);
  result.points = SampleSurfacePoints(model, labels, options.sampling, options.render, &result.summary.surface_area_m2);
  const int n = static_cast<int>(result.points.size());
  const int num_cameras = static_cast<int>(cameras.size());

  Tracks& tracks = result.tracks;
  tracks = Tracks::Zeros(num_frames, n);
  for (int i = 0; i < n; ++i) {
    tracks.label[i] = static_cast<uint8_t>(result.points[i].label);
    tracks.query_frame[i] = options.sampling.sample_frame;
    ++result.summary.points_per_label[static_cast<int>(result.points[i].label)];
  }
  for (int c : cameras) tracks.camera_names.push_back(model->camera_name(c));
  tracks.visible_per_camera.assign(static_cast<size_t>(num_cameras) * num_frames * n, 0);
  tracks.frame_numbers.resize(num_frames);
  tracks.timestamps_s.resize(num_frames);

  auto renderer = std::make_unique<SimRenderer>(model, options.render);
  result.rig.cameras.resize(num_cameras);
  std::vector<std::vector<Eigen::Isometry3d>> poses(num_cameras);
  std::vector<int64_t> visible_count(num_cameras, 0);

  const mjData* d = model->impl().data;
  ProgressStart(progress, "replay", num_frames);
  for (int f = 0; f < num_frames; ++f) {
    model->SetState(states, state_of_frame[f]);
    tracks.frame_numbers[f] = f;
    tracks.timestamps_s[f] = states.time_s[state_of_frame[f]];
    const std::vector<float> world = SurfacePointsInWorld(*model, result.points);
    std::copy(world.begin(), world.end(), tracks.points.begin() + static_cast<size_t>(f) * n * 3);
    for (int k = 0; k < num_cameras; ++k) {
      const int c = cameras[k];
      const SimImages images = renderer->Render(c);
      const CameraIntrinsics intrinsics = renderer->Intrinsics(c);
      const Eigen::Isometry3d world_from_camera = renderer->WorldFromCamera(c);
      poses[k].push_back(world_from_camera);
      const Eigen::Isometry3d camera_from_world = world_from_camera.inverse();
      uint8_t* visible = &tracks.visible_in(k, f, 0);
      for (int i = 0; i < n; ++i) {
        const Vec3 p = camera_from_world * Vec3(world[3 * i], world[3 * i + 1], world[3 * i + 2]);
        if (p.z() <= 0) continue;
        const SimSurfacePoint& surface = result.points[i];
        const mjtNum* r = d->geom_xmat + 9 * surface.geom;
        const Vec3 n_geom(surface.normal_in_geom[0], surface.normal_in_geom[1], surface.normal_in_geom[2]);
        const Vec3 n_world(r[0] * n_geom[0] + r[1] * n_geom[1] + r[2] * n_geom[2],
                           r[3] * n_geom[0] + r[4] * n_geom[1] + r[5] * n_geom[2],
                           r[6] * n_geom[0] + r[7] * n_geom[1] + r[8] * n_geom[2]);
        const Vec3 n = camera_from_world.linear() * n_world;
        if (n.dot(p) >= 0) continue;  // faces away from the camera
        const long u = std::lround(intrinsics.fx * p.x() / p.z() + intrinsics.cx);
        const long v = std::lround(intrinsics.fy * p.y() / p.z() + intrinsics.cy);
        if (u < 0 || v < 0 || u >= images.width || v >= images.height) continue;
        const size_t pixel = static_cast<size_t>(v) * images.width + u;
        if (images.geom[pixel] != surface.geom) continue;
        // Depth of the point's tangent plane along the ray of the pixel centre (z = 1 on the ray).
        const Vec3 ray((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, 1.0);
        const double along = n.dot(ray);
        const double expected_z = std::abs(along) > 0.05 * ray.norm() ? n.dot(p) / along : p.z();
        const double tolerance =
            options.visibility.depth_tolerance_m + options.visibility.depth_tolerance_rel * expected_z;
        if (std::abs(images.depth_m[pixel] - expected_z) > tolerance) continue;
        visible[i] = 1;
        ++visible_count[k];
      }
    }
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);

  for (int f = 0; f < num_frames; ++f) {
    for (int i = 0; i < n; ++i) {
      uint8_t any = 0;
      for (int k = 0; k < num_cameras; ++k) any |= tracks.visible_in(k, f, i);
      tracks.visible[static_cast<size_t>(f) * n + i] = any;
      result.summary.visible_fraction += any;
      const double moved = (tracks.point(f, i) - tracks.point(options.sampling.sample_frame, i)).cast<double>().norm();
      result.summary.max_displacement_m = std::max(result.summary.max_displacement_m, moved);
    }
  }
  const double cells = static_cast<double>(num_frames) * n;
  result.summary.visible_fraction /= cells;
  for (int k = 0; k < num_cameras; ++k) {
    result.rig.cameras[k] = MakeSimRigCamera(model->camera_name(cameras[k]), renderer->Intrinsics(cameras[k]),
                                             options.render.depth_scale_m, poses[k]);
    const RigCamera& camera = result.rig.cameras[k];
    result.summary.cameras.push_back(camera.name);
    result.summary.visible_fraction_per_camera.push_back(visible_count[k] / cells);
  }
  result.summary.num_states = states.size();
  result.summary.num_frames = num_frames;
  result.summary.num_points = n;
  return result;
}

}  // namespace p4d
