#include "geometry/rig.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text_lines.h"
#include "core/yaml_fields.h"
#include "geometry/rigid.h"

namespace p4d {
namespace fs = std::filesystem;
namespace {

constexpr double kRigidTolerance = 1e-5;

// The keys of a rig file (docs/formats.md): any other is refused, naming the closest of these.
const std::vector<std::string> kRigKeys = {"format_version", "cameras"};
const std::vector<std::string> kCameraKeys = {
    "name", "width", "height", "fx", "fy", "cx", "cy", "distortion_model", "distortion", "intrinsics_file",
    "depth_scale_m", "world_from_camera", "world_from_camera_file"};

Eigen::Isometry3d ParseTransform(const YAML::Node& node, const Fields& fields, const std::string& field) {
  // Accept a list of 4 rows or a flat list of 16 numbers, both row-major.
  Eigen::Matrix4d matrix;
  if (node.IsSequence() && node.size() == 4) {
    for (int r = 0; r < 4; ++r) {
      std::vector<double> row = fields.Numbers(node[r], field + "[" + std::to_string(r) + "]", 4);
      for (int c = 0; c < 4; ++c) matrix(r, c) = row[c];
    }
  } else {
    std::vector<double> flat = fields.Numbers(node, field, 16);
    for (int i = 0; i < 16; ++i) matrix(i / 4, i % 4) = flat[i];
  }
  std::string why;
  if (!IsRigid(matrix, kRigidTolerance, &why)) {
    throw InputError(fields.path(), fields.Name(field), "a rigid 4x4 transform", why);
  }
  return ToIsometry(matrix);
}

void ParseInlineIntrinsics(const YAML::Node& node, const Fields& fields, CameraIntrinsics* k) {
  k->width = fields.Get<int>(node, "width", "an integer number of pixels");
  k->height = fields.Get<int>(node, "height", "an integer number of pixels");
  k->fx = fields.Get<double>(node, "fx", "a number (pixels)");
  k->fy = fields.Get<double>(node, "fy", "a number (pixels)");
  k->cx = fields.Get<double>(node, "cx", "a number (pixels)");
  k->cy = fields.Get<double>(node, "cy", "a number (pixels)");
  const std::string model = node["distortion_model"] ? fields.Get<std::string>(node, "distortion_model", "none or opencv")
                                                     : std::string("none");
  if (!ParseDistortionModel(model, &k->distortion_model)) {
    throw InputError(fields.path(), fields.Name("distortion_model"), "none or opencv", "'" + model + "'");
  }
  if (k->distortion_model == DistortionModel::kOpenCv) {
    const YAML::Node coefficients = fields.Require(node, "distortion");
    // OpenCV writes 4, 5 or more coefficients; we use k1 k2 p1 p2 [k3].
    const size_t count = coefficients.IsSequence() && coefficients.size() == 4 ? 4 : 5;
    std::vector<double> values = fields.Numbers(coefficients, "distortion", count);
    for (size_t i = 0; i < values.size(); ++i) k->distortion[i] = values[i];
  }
}

std::string FormatDouble(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

YAML::Node TransformNode(const Eigen::Isometry3d& transform) {
  YAML::Node rows(YAML::NodeType::Sequence);
  const Eigen::Matrix4d m = transform.matrix();
  for (int r = 0; r < 4; ++r) {
    YAML::Node row(YAML::NodeType::Sequence);
    row.SetStyle(YAML::EmitterStyle::Flow);
    for (int c = 0; c < 4; ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

YAML::Node RigNode(const Rig& rig) {
  YAML::Node root;
  root["format_version"] = kRigFormatVersion;
  YAML::Node cameras(YAML::NodeType::Sequence);
  for (const RigCamera& camera : rig.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    YAML::Node node;
    node["name"] = camera.name;
    node["width"] = k.width;
    node["height"] = k.height;
    node["fx"] = k.fx;
    node["fy"] = k.fy;
    node["cx"] = k.cx;
    node["cy"] = k.cy;
    node["distortion_model"] = DistortionModelName(k.distortion_model);
    if (k.distortion_model == DistortionModel::kOpenCv) {
      YAML::Node coefficients(YAML::NodeType::Sequence);
      coefficients.SetStyle(YAML::EmitterStyle::Flow);
      for (double d : k.distortion) coefficients.push_back(d);
      node["distortion"] = coefficients;
    }
    node["depth_scale_m"] = camera.depth_scale_m;
    if (camera.is_moving()) {
      node["world_from_camera_file"] = camera.poses_file.empty() ? camera.name + "/poses.txt" : camera.poses_file;
    } else {
      node["world_from_camera"] = TransformNode(*camera.static_world_from_camera);
    }
    cameras.push_back(node);
  }
  root["cameras"] = cameras;
  return root;
}

std::string Emit(const YAML::Node& node) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << node;
  return std::string(out.c_str()) + "\n";
}

}  // namespace

Eigen::Isometry3d RigCamera::WorldFromCamera(int64_t frame) const {
  if (static_world_from_camera) return *static_world_from_camera;
  auto it = world_from_camera_per_frame.find(frame);
  if (it == world_from_camera_per_frame.end()) {
    throw InputError(!poses_path.empty() ? poses_path : poses_file.empty() ? name : poses_file,
                     "frame " + std::to_string(frame),
                     "a world_from_camera pose for every frame of camera '" + name + "'", "no pose");
  }
  return it->second;
}

const RigCamera* Rig::Find(const std::string& name) const {
  for (const RigCamera& camera : cameras) {
    if (camera.name == name) return &camera;
  }
  return nullptr;
}

Rig ReadRig(const std::string& path) {
  return ReadYaml(path, [&](const YAML::Node& root) -> Rig {
    const Fields top(path, "");
    if (!root.IsMap()) throw InputError(path, "top level", "a YAML mapping", Describe(root));
    top.CheckKeys(root, kRigKeys);
    const int version = top.Get<int>(root, "format_version", "an integer");
    if (version != kRigFormatVersion) {
      throw InputError(path, "format_version", std::to_string(kRigFormatVersion), std::to_string(version));
    }
    const YAML::Node cameras = top.Require(root, "cameras");
    if (!cameras.IsSequence() || cameras.size() == 0) {
      throw InputError(path, "cameras", "a non-empty list of cameras", Describe(cameras));
    }
    const fs::path folder = fs::path(path).parent_path();
    Rig rig;
    std::set<std::string> names;
    for (size_t i = 0; i < cameras.size(); ++i) {
      const YAML::Node node = cameras[i];
      const Fields fields(path, "cameras[" + std::to_string(i) + "]");
      if (!node.IsMap()) throw InputError(path, fields.Name(""), "a camera mapping", Describe(node));
      fields.CheckKeys(node, kCameraKeys);
      RigCamera camera;
      camera.name = fields.Get<std::string>(node, "name", "a camera name");
      // The name is a folder name in episodes and outputs: '.', '..' or a path would lead outside them.
      if (camera.name.empty() || camera.name.find_first_of("/\\") != std::string::npos || camera.name == "." ||
          camera.name == ".." || camera.name[0] == '.') {
        throw InputError(path, fields.Name("name"), "a folder name (no '/', not starting with '.')", "'" + camera.name + "'");
      }
      if (!names.insert(camera.name).second) {
        throw InputError(path, fields.Name("name"), "a unique camera name", "'" + camera.name + "' twice");
      }
      if (node["intrinsics_file"]) {
        const std::string file = fields.Get<std::string>(node, "intrinsics_file", "a path");
        camera.intrinsics = ReadIntrinsicsFile((folder / file).string());
      } else {
        ParseInlineIntrinsics(node, fields, &camera.intrinsics);
      }
      camera.intrinsics.Check(path + ": " + fields.Name("intrinsics"));
      camera.depth_scale_m = fields.Get<double>(node, "depth_scale_m", "a number (metres per depth unit)");
      if (!(camera.depth_scale_m > 0) || !std::isfinite(camera.depth_scale_m)) {
        throw InputError(path, fields.Name("depth_scale_m"), "a positive number of metres per depth unit",
                         FormatDouble(camera.depth_scale_m));
      }
      const bool has_static = static_cast<bool>(node["world_from_camera"]);
      const bool has_file = static_cast<bool>(node["world_from_camera_file"]);
      if (has_static == has_file) {
        throw InputError(path, fields.Name("world_from_camera"),
                         "exactly one of world_from_camera and world_from_camera_file", has_static ? "both" : "neither");
      }
      if (has_static) {
        camera.static_world_from_camera = ParseTransform(node["world_from_camera"], fields, "world_from_camera");
      } else {
        camera.poses_file = fields.Get<std::string>(node, "world_from_camera_file", "a path");
        camera.poses_path = (folder / camera.poses_file).string();
        camera.world_from_camera_per_frame = ReadPoseFile(camera.poses_path);
      }
      rig.cameras.push_back(std::move(camera));
    }
    return rig;
  });
}

std::string RigToYaml(const Rig& rig) { return Emit(RigNode(rig)); }

void WriteRig(const Rig& rig, const std::string& path) {
  const fs::path folder = fs::path(path).parent_path();
  for (const RigCamera& camera : rig.cameras) {
    if (!camera.is_moving()) continue;
    const fs::path poses = folder / (camera.poses_file.empty() ? camera.name + "/poses.txt" : camera.poses_file);
    fs::create_directories(poses.parent_path());
    WritePoseFile(camera.world_from_camera_per_frame, poses.string());
  }
  WriteFileAtomically(path, RigToYaml(rig));
}

std::map<int64_t, Eigen::Isometry3d> ReadPoseFile(const std::string& path) {
  std::map<int64_t, Eigen::Isometry3d> poses;
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    std::istringstream all(line);
    std::vector<std::string> tokens;
    for (std::string token; all >> token;) tokens.push_back(token);
    const std::string where = "line " + std::to_string(line_number);
    if (tokens.size() != 8) {
      throw InputError(path, where, "'frame tx ty tz qx qy qz qw' (8 fields)", std::to_string(tokens.size()) + " fields");
    }
    // A whole number of at most 18 digits (an optional '-'), read without exceptions.
    const size_t sign = tokens[0][0] == '-' ? 1 : 0;
    const std::string digits = tokens[0].substr(sign);
    if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError(path, where + ": frame", "a frame number", "'" + tokens[0] + "'");
    }
    const int64_t frame = std::strtoll(tokens[0].c_str(), nullptr, 10);
    static const char* const kNames[] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    double values[7];
    for (int i = 0; i < 7; ++i) {
      char* end = nullptr;
      values[i] = std::strtod(tokens[i + 1].c_str(), &end);
      if (end == tokens[i + 1].c_str() || *end != '\0' || !std::isfinite(values[i])) {
        throw InputError(path, where + ": " + kNames[i], "a finite number", "'" + tokens[i + 1] + "'");
      }
    }
    const double* t = values;
    const double* q = values + 3;
    const Eigen::Quaterniond rotation(q[3], q[0], q[1], q[2]);
    if (std::abs(rotation.norm() - 1.0) > 1e-3) {
      throw InputError(path, where, "a unit quaternion", "norm " + FormatDouble(rotation.norm()));
    }
    if (!poses.emplace(frame, IsometryFromTranslationQuaternion({t[0], t[1], t[2]}, rotation)).second) {
      throw InputError(path, where, "one pose per frame", "frame " + std::to_string(frame) + " twice");
    }
  });
  if (poses.empty()) throw InputError(path, "poses", "at least one 'frame tx ty tz qx qy qz qw' line", "none");
  return poses;
}

void WritePoseFile(const std::map<int64_t, Eigen::Isometry3d>& world_from_camera, const std::string& path) {
  std::ostringstream out;
  out.precision(17);
  out << "# frame tx ty tz qx qy qz qw (world_from_camera, metres)\n";
  for (const auto& [frame, pose] : world_from_camera) {
    const Eigen::Quaterniond q(pose.linear());
    const Eigen::Vector3d t = pose.translation();
    out << frame << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
        << ' ' << q.w() << '\n';
  }
  WriteFileAtomically(path, out.str());
}

namespace {

// The distortion models OpenCV writes: 4, 5, 8, 12 or 14 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]).
bool IsOpenCvDistortionCount(size_t count) {
  return count == 0 || count == 4 || count == 5 || count == 8 || count == 12 || count == 14;
}

// The data of an !!opencv-matrix node whose rows x cols must be `count` (or, count 0, any of OpenCV's distortion
// counts).
std::vector<double> OpenCvMatrixData(const Fields& fields, const YAML::Node& root, const std::string& name,
                                     size_t count) {
  const YAML::Node node = fields.Require(root, name);
  const int rows = fields.Get<int>(node, "rows", "an integer"), cols = fields.Get<int>(node, "cols", "an integer");
  const YAML::Node data = fields.Require(node, "data");
  const int64_t declared = int64_t{rows} * cols;
  const bool fits = rows >= 0 && cols >= 0 && data.IsSequence() && static_cast<int64_t>(data.size()) == declared &&
                    (count > 0 ? data.size() == count : IsOpenCvDistortionCount(data.size()));
  if (!fits) {
    throw InputError(fields.path(), name, count > 0 ? "a " + std::to_string(count) + "-value matrix with rows x cols values"
                                                    : "4, 5, 8, 12 or 14 coefficients, rows x cols of them",
                     std::to_string(rows) + " x " + std::to_string(cols) + " and " + Describe(data));
  }
  return fields.Numbers(data, name + ".data", data.size());
}

// An OpenCV FileStorage intrinsics file (the layout of OpenCV's calibration sample). Read by yaml-cpp once the
// "%YAML:1.0" directive line (OpenCV's own, not YAML 1.2) is dropped: OpenCV's parser throws std::length_error and
// allocates what a malformed matrix declares on bad files, yaml-cpp reports them.
CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path, const std::string& text) {
  const size_t first_line_end = text.find('\n');
  YAML::Node root;
  try {
    root = YAML::Load(first_line_end == std::string::npos ? std::string() : text.substr(first_line_end + 1));
  } catch (const YAML::Exception& e) {
    throw InputError(path, "YAML syntax", "an OpenCV FileStorage YAML file",
                     "an error at line " + std::to_string(e.mark.line + 2) + ": " + e.msg);
  }
  const Fields fields(path, "");
  CameraIntrinsics k;
  k.width = fields.Get<int>(root, "image_width", "an integer number of pixels");
  k.height = fields.Get<int>(root, "image_height", "an integer number of pixels");
  const std::vector<double> m = OpenCvMatrixData(fields, root, "camera_matrix", 9);
  k.fx = m[0];
  k.fy = m[4];
  k.cx = m[2];
  k.cy = m[5];
  if (root.IsMap() && root["distortion_coefficients"]) {
    const std::vector<double> d = OpenCvMatrixData(fields, root, "distortion_coefficients", 0);
    for (size_t i = 5; i < d.size(); ++i) {
      if (d[i] != 0) {
        throw InputError(path, "distortion_coefficients", "only k1 k2 p1 p2 k3 non-zero (rational and prism "
                         "models are not supported)", "coefficient " + std::to_string(i) + " non-zero");
      }
    }
    for (size_t i = 0; i < std::min<size_t>(d.size(), 5); ++i) k.distortion[i] = d[i];
    k.distortion_model = d.empty() ? DistortionModel::kNone : DistortionModel::kOpenCv;
  }
  return k;
}

}  // namespace

CameraIntrinsics ReadIntrinsicsFile(const std::string& path) {
  const std::string text = ReadFileToString(path);
  CameraIntrinsics k;
  if (text.rfind("%YAML:1.0", 0) == 0 || text.rfind("%YAML 1.0", 0) == 0) {
    try {
      k = ReadOpenCvIntrinsics(path, text);
    } catch (const YAML::Exception& e) {
      ThrowLayoutError(path, e, 1);  // after the directive line
    }
  } else {
    ReadYaml(path, [&](const YAML::Node& root) {
      const Fields fields(path, "");
      k.width = fields.Get<int>(root, "image_width", "an integer number of pixels");
      k.height = fields.Get<int>(root, "image_height", "an integer number of pixels");
      const YAML::Node matrix = fields.Require(root, "camera_matrix");
      std::vector<double> m = fields.Numbers(fields.Require(matrix, "data"), "camera_matrix.data", 9);
      k.fx = m[0];
      k.fy = m[4];
      k.cx = m[2];
      k.cy = m[5];
      const std::string model = root["distortion_model"]
                                    ? fields.Get<std::string>(root, "distortion_model", "plumb_bob")
                                    : std::string("plumb_bob");
      if (model != "plumb_bob") {
        throw InputError(path, "distortion_model", "plumb_bob (OpenCV k1 k2 p1 p2 k3)", "'" + model + "'");
      }
      if (root["distortion_coefficients"]) {
        const YAML::Node data = fields.Require(root["distortion_coefficients"], "data");
        if (!data.IsSequence() || data.size() > 5) {
          throw InputError(path, "distortion_coefficients.data", "a list of up to 5 numbers", Describe(data));
        }
        std::vector<double> d = fields.Numbers(data, "distortion_coefficients.data", data.size());
        for (size_t i = 0; i < d.size(); ++i) k.distortion[i] = d[i];
        k.distortion_model = d.empty() ? DistortionModel::kNone : DistortionModel::kOpenCv;
      }
    });
  }
  k.Check(path);
  return k;
}

void WriteOpenCvIntrinsics(const CameraIntrinsics& k, const std::string& path) {
  cv::FileStorage storage(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  storage << "image_width" << k.width << "image_height" << k.height;
  storage << "camera_matrix" << cv::Mat(cv::Matx33d(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1));
  storage << "distortion_coefficients" << cv::Mat(5, 1, CV_64F, const_cast<double*>(k.distortion.data())).clone();
  WriteFileAtomically(path, storage.releaseAndGetString());
}

void WriteRosCameraInfo(const CameraIntrinsics& k, const std::string& camera_name, const std::string& path) {
  auto matrix = [](int rows, int cols, const std::vector<double>& data) {
    YAML::Node node;
    node["rows"] = rows;
    node["cols"] = cols;
    YAML::Node values(YAML::NodeType::Sequence);
    values.SetStyle(YAML::EmitterStyle::Flow);
    for (double v : data) values.push_back(v);
    node["data"] = values;
    return node;
  };
  YAML::Node root;
  root["image_width"] = k.width;
  root["image_height"] = k.height;
  root["camera_name"] = camera_name;
  root["camera_matrix"] = matrix(3, 3, {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1});
  root["distortion_model"] = "plumb_bob";
  root["distortion_coefficients"] = matrix(1, 5, std::vector<double>(k.distortion.begin(), k.distortion.end()));
  root["rectification_matrix"] = matrix(3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  root["projection_matrix"] = matrix(3, 4, {k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0});
  WriteFileAtomically(path, Emit(root));
}

}  // namespace p4d
