#include "tracks/sim/robot_kinematics.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text_lines.h"
#include "tracks/sim/sim_internal.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_tracks.h"

namespace p4d {
namespace fs = std::filesystem;

RobotKinematics::RobotKinematics(const std::string& model_path, const Episode& episode) {
  model_ = SimModel::Load(model_path, SimModelOptions{});
  const std::string path = (fs::path(episode.path) / "proprio.csv").string();
  if (!fs::exists(path)) {
    throw InputError(path, "file", "the episode's robot joint positions (needed by robot_model)", "no such file");
  }
  // The column names: the last "# frame, ..." comment line.
  std::vector<std::string> names;
  std::istringstream text(ReadFileToString(path));
  for (std::string raw; std::getline(text, raw);) {
    const size_t hash = raw.find('#');
    if (hash == std::string::npos) continue;
    std::string comment = raw.substr(hash + 1);
    std::vector<std::string> fields;
    std::string field;
    for (char ch : comment + ",") {
      if (ch == ',') {
        fields.push_back(Trim(field));
        field.clear();
      } else {
        field += ch;
      }
    }
    if (!fields.empty() && fields[0] == "frame") names.assign(fields.begin() + 1, fields.end());
  }
  if (names.empty()) throw InputError(path, "header", "a '# frame, <joint>, ...' comment naming the columns", "none");
  const mjModel* m = model_->impl().model;
  for (const std::string& name : names) {
    const int joint = model_->FindJoint(name);
    if (joint < 0) throw InputError(path, "column '" + name + "'", "a joint of " + model_path, "none of that name");
    address_.push_back(m->jnt_qposadr[joint]);
  }
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::vector<double> row = ParseNumbers(path, line_number, line);
    if (row.size() != names.size() + 1) {
      throw InputError(path + ": line " + std::to_string(line_number), "row",
                       std::to_string(names.size() + 1) + " values (frame and the named joints)",
                       std::to_string(row.size()));
    }
    rows_[static_cast<int64_t>(row[0])] = std::vector<double>(row.begin() + 1, row.end());
  });
  for (int64_t frame : episode.frames) {
    if (!rows_.count(frame)) {
      throw InputError(path, "frame " + std::to_string(frame), "a row for every episode frame", "none");
    }
  }
}

RobotKinematics::~RobotKinematics() = default;

int RobotKinematics::FindPosedBody(const std::string& name) const {
  const int body = model_->FindBody(name);
  if (body < 0) return -1;
  const mjModel* m = model_->impl().model;
  for (int b = body; b > 0; b = m->body_parentid[b]) {
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (std::find(address_.begin(), address_.end(), m->jnt_qposadr[j]) == address_.end()) return -1;
    }
  }
  return body;
}

std::vector<Eigen::Isometry3d> RobotKinematics::Poses(int64_t frame, const std::vector<int>& bodies) {
  const mjModel* m = model_->impl().model;
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  const std::vector<double>& row = rows_.at(frame);
  for (size_t k = 0; k < row.size(); ++k) qpos[address_[k]] = row[k];
  model_->SetPositions(qpos.data(), 0);
  std::vector<Eigen::Isometry3d> poses;
  for (int body : bodies) poses.push_back(model_->WorldFromBody(body));
  return poses;
}

std::vector<int> RobotKinematics::RobotBodies() const {
  const mjModel* m = model_->impl().model;
  // The world's child whose subtree holds the proprio joints.
  int root = -1;
  for (int j = 0; j < m->njnt && root < 0; ++j) {
    if (std::find(address_.begin(), address_.end(), m->jnt_qposadr[j]) == address_.end()) continue;
    int b = m->jnt_bodyid[j];
    while (m->body_parentid[b] != 0) b = m->body_parentid[b];
    root = b;
  }
  std::vector<int> bodies;
  if (root < 0) return bodies;
  for (int b = 1; b < m->nbody; ++b) {
    int top = b;
    while (m->body_parentid[top] != 0) top = m->body_parentid[top];
    if (top == root && FindPosedBody(model_->body_name(b)) == b) bodies.push_back(b);
  }
  return bodies;
}

std::string RobotKinematics::BodyName(int body) const { return model_->body_name(body); }

namespace {

class RobotSurface : public KnownBodies {
 public:
  RobotSurface(const std::string& model_path, const Episode& episode, double points_per_m2, uint64_t seed)
      : kinematics_(model_path, episode), episode_(episode) {
    SimModel* model = kinematics_.model();
    const mjModel* m = model->impl().model;
    bodies_ = kinematics_.RobotBodies();
    if (bodies_.empty()) {
      throw InputError(model_path, "robot", "bodies moved by the joints of proprio.csv", "none");
    }
    std::vector<PointLabel> labels(m->nbody, PointLabel::kBackground);
    std::vector<int> index_of_body(m->nbody, -1);
    for (size_t k = 0; k < bodies_.size(); ++k) {
      labels[bodies_[k]] = PointLabel::kRobot;
      index_of_body[bodies_[k]] = static_cast<int>(k);
    }
    kinematics_.Poses(episode.frames[0], {});
    SimSamplingOptions sampling;
    sampling.seed = seed;
    sampling.cube_center_body = model->body_name(bodies_[0]);
    sampling.cube_side_m = 10;
    sampling.robot_share = 1;
    sampling.object_share = 0;
    sampling.background_share = 0;
    sampling.candidates_per_point = 1;
    sampling.num_points = 1;
    std::array<double, 4> area{};
    SampleSurfacePoints(model, labels, sampling, SimRenderOptions{}, &area);
    sampling.num_points = std::clamp(static_cast<int>(area[static_cast<int>(PointLabel::kRobot)] * points_per_m2),
                                     1, 1000000);
    points_ = SampleSurfacePoints(model, labels, sampling, SimRenderOptions{});
    for (const SimSurfacePoint& p : points_) body_of_point_.push_back(index_of_body[m->geom_bodyid[p.geom]]);
  }
  std::vector<std::string> BodyNames() const override {
    std::vector<std::string> names;
    for (int b : bodies_) names.push_back(kinematics_.BodyName(b));
    return names;
  }
  void SurfaceAt(int frame_index, std::vector<Eigen::Vector3f>* points_in_world, std::vector<int>* body) override {
    kinematics_.Poses(episode_.frames[frame_index], {});
    const std::vector<float> xyz = SurfacePointsInWorld(*kinematics_.model(), points_);
    points_in_world->clear();
    for (size_t i = 0; i < points_.size(); ++i) points_in_world->emplace_back(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    *body = body_of_point_;
  }

 private:
  RobotKinematics kinematics_;
  const Episode& episode_;
  std::vector<int> bodies_;
  std::vector<SimSurfacePoint> points_;
  std::vector<int> body_of_point_;
};

}  // namespace

std::unique_ptr<KnownBodies> MakeRobotSurface(const std::string& model_path, const Episode& episode,
                                              double points_per_m2, uint64_t seed) {
  return std::make_unique<RobotSurface>(model_path, episode, points_per_m2, seed);
}

}  // namespace p4d
