#include "geometry/robomimic/robomimic_episode.h"

#include <H5Cpp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace p4d {
namespace {

// Metres per unit of the 16-bit depth images the float depth is stored into: 0.1 mm, up to 6.55 m (farther is no
// depth: a simulated background at the far plane).
constexpr double kDepthScaleM = 1e-4;
// Auto-detection: a z-buffer's values lie in [0, 1] and crowd near 1 (every surface beyond a few near-plane
// distances); metric depth of a scene with anything beyond 1 m has values above 1.
constexpr double kZBufferMedianMin = 0.9;
// robosuite's K puts the principal point at W / 2, H / 2 (pixel edges at integers); P4D's convention has pixel
// centres at integers.
constexpr double kPixelCentreShift = 0.5;
constexpr double kRotationTolerance = 1e-4;

// Where one camera's frames are in the file and how to read them.
struct Hdf5Camera {
  std::string image_dataset;  // e.g. "data/demo_0/obs/agentview_image"
  std::string depth_dataset;  // e.g. "data/demo_0/obs/agentview_depth"
  bool zbuffer = false;       // depth is robosuite's normalised z-buffer (else metres)
  bool bottom_up = false;     // rows are stored bottom-up (raw robosuite) and are flipped when read
  double znear_m = 0;         // z-buffer: near and far clip planes
  double zfar_m = 0;
};

class RobomimicSource : public FrameSource {
 public:
  std::string file;
  std::vector<Hdf5Camera> cameras;  // rig order
  RgbdFrame Load(const Episode& episode, int camera, int frame_index, bool color, bool depth) const override;
  std::string DepthName(int camera, int frame_index) const override {
    return file + ": " + cameras[static_cast<size_t>(camera)].depth_dataset + "[" + std::to_string(frame_index) + "]";
  }
};

struct Shape {
  hsize_t frames = 0, height = 0, width = 0;
};

Shape ShapeOf(const H5::DataSet& dataset, const std::string& where, bool image) {
  const H5::DataSpace space = dataset.getSpace();
  const int rank = space.getSimpleExtentNdims();
  hsize_t dims[4] = {0, 0, 0, 1};
  if (rank >= 3 && rank <= 4) space.getSimpleExtentDims(dims);
  const bool ok = image ? rank == 4 && dims[3] == 3 : (rank == 3 || (rank == 4 && dims[3] == 1));
  if (!ok) {
    throw InputError(where, "shape", image ? "[T, H, W, 3]" : "[T, H, W] or [T, H, W, 1]",
                     "rank " + std::to_string(rank));
  }
  return {dims[0], dims[1], dims[2]};
}

std::string StringAttribute(const H5::Group& group, const std::string& where, const char* name) {
  if (!group.attrExists(name)) {
    throw InputError(where, name, "robomimic's camera intrinsics and extrinsics (dataset_states_to_obs.py)", "none");
  }
  const H5::Attribute attribute = group.openAttribute(name);
  std::string value;
  attribute.read(attribute.getStrType(), value);
  return value;
}

// Reads frame `frame` of a [T, H, W, C] dataset as `type` into `out` (H * W * C values).
template <typename T>
void ReadFrame(const H5::DataSet& dataset, const H5::PredType& type, hsize_t frame, std::vector<T>* out) {
  H5::DataSpace space = dataset.getSpace();
  const int rank = space.getSimpleExtentNdims();
  hsize_t dims[4] = {0, 0, 0, 1};
  space.getSimpleExtentDims(dims);
  hsize_t start[4] = {frame, 0, 0, 0};
  hsize_t count[4] = {1, dims[1], dims[2], dims[3]};
  space.selectHyperslab(H5S_SELECT_SET, count, start);
  out->resize(static_cast<size_t>(dims[1] * dims[2] * (rank == 4 ? dims[3] : 1)));
  const H5::DataSpace memory(rank, count);
  dataset.read(out->data(), type, memory, space);
}

// Decides the depth encoding from the first frame's values.
bool LooksLikeZBuffer(std::vector<float> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](float v) { return !std::isfinite(v) || v <= 0; }),
               values.end());
  if (values.empty()) return false;
  const auto [low, high] = std::minmax_element(values.begin(), values.end());
  if (*low < 0 || *high > 1) return false;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2] > kZBufferMedianMin;
}

Eigen::Isometry3d PoseFrom(const nlohmann::json& m, const std::string& where) {
  Eigen::Matrix4d matrix;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) matrix(r, c) = m.at(r).at(c).get<double>();
  }
  const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
  if (!(rotation.transpose() * rotation).isIdentity(kRotationTolerance)) {
    throw InputError(where, "extrinsics", "a rigid 4x4 camera pose", "a matrix whose rotation is not orthonormal");
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = matrix.topRightCorner<3, 1>();
  return pose;
}

CameraIntrinsics IntrinsicsFrom(const nlohmann::json& k, const Shape& shape, const std::string& where) {
  CameraIntrinsics intrinsics;
  intrinsics.width = static_cast<int>(shape.width);
  intrinsics.height = static_cast<int>(shape.height);
  intrinsics.fx = k.at(0).at(0).get<double>();
  intrinsics.fy = k.at(1).at(1).get<double>();
  intrinsics.cx = k.at(0).at(2).get<double>() - kPixelCentreShift;
  intrinsics.cy = k.at(1).at(2).get<double>() - kPixelCentreShift;
  intrinsics.Check(where);
  return intrinsics;
}

// Adds camera `name` of the demo to the episode: its rig entry and datasets.
void AddCamera(const H5::H5File& h5, const std::string& group, const std::string& name, const nlohmann::json& info,
               RobomimicSource* source, Episode* episode) {
  const std::string& file = source->file;
  const std::string where = file + ": " + group + ": camera_info." + name;
  Hdf5Camera camera;
  camera.image_dataset = group + "/obs/" + name + "_image";
  camera.depth_dataset = group + "/obs/" + name + "_depth";
  for (const std::string* dataset : {&camera.image_dataset, &camera.depth_dataset}) {
    if (!h5.nameExists(*dataset)) throw InputError(file, *dataset, "a dataset", "none");
  }
  const Shape image = ShapeOf(h5.openDataSet(camera.image_dataset), file + ": " + camera.image_dataset, true);
  const Shape depth = ShapeOf(h5.openDataSet(camera.depth_dataset), file + ": " + camera.depth_dataset, false);
  if (image.frames != depth.frames || image.height != depth.height || image.width != depth.width) {
    throw InputError(file, camera.depth_dataset, "the shape of " + camera.image_dataset,
                     std::to_string(depth.frames) + "x" + std::to_string(depth.height) + "x" + std::to_string(depth.width));
  }
  if (!episode->frames.empty() && episode->frames.size() != image.frames) {
    throw InputError(file, camera.image_dataset, std::to_string(episode->frames.size()) + " frames",
                     std::to_string(image.frames));
  }
  if (image.frames == 0) throw InputError(file, camera.image_dataset, "at least one frame", "0");
  RigCamera rig_camera;
  rig_camera.name = name;
  try {
    rig_camera.intrinsics = IntrinsicsFrom(info.at("intrinsics"), image, where);
    rig_camera.static_world_from_camera = PoseFrom(info.at("extrinsics"), where);
  } catch (const nlohmann::json::exception&) {
    throw InputError(where, "intrinsics/extrinsics", "a 3x3 K and a 4x4 pose", "something else");
  }
  rig_camera.depth_scale_m = kDepthScaleM;
  episode->rig.cameras.push_back(rig_camera);
  source->cameras.push_back(camera);
  episode->files.emplace_back(static_cast<size_t>(image.frames));
  if (episode->frames.empty()) {
    for (hsize_t f = 0; f < image.frames; ++f) episode->frames.push_back(static_cast<int64_t>(f));
  }
}

// Decides the depth encoding (the option, or from the first camera's first frame) and sets it on every camera.
void SetDepthEncoding(const H5::H5File& h5, const EpisodeOptions& options, RobomimicSource* source,
                      Episode* episode) {
  bool zbuffer = options.robomimic_depth == Hdf5Depth::kZBuffer;
  if (options.robomimic_depth == Hdf5Depth::kAuto) {
    std::vector<float> values;
    ReadFrame(h5.openDataSet(source->cameras[0].depth_dataset), H5::PredType::NATIVE_FLOAT, 0, &values);
    zbuffer = LooksLikeZBuffer(values);
  }
  const char* how = options.robomimic_depth == Hdf5Depth::kAuto ? "detected" : "--robomimic-depth";
  if (zbuffer && !(options.robomimic_znear_m > 0 && options.robomimic_zfar_m > options.robomimic_znear_m)) {
    throw InputError(episode->path, "depth",
                     "metric depth, or --robomimic-znear-m and --robomimic-zfar-m for this normalised z-buffer "
                     "(MuJoCo: znear and zfar x the model's extent)",
                     std::string("a z-buffer (") + how + ") without them");
  }
  for (Hdf5Camera& camera : source->cameras) {
    camera.zbuffer = zbuffer;
    camera.bottom_up = zbuffer;
    camera.znear_m = options.robomimic_znear_m;
    camera.zfar_m = options.robomimic_zfar_m;
  }
  episode->depth_source = zbuffer ? std::string("normalised z-buffer, bottom-up (raw robosuite; ") + how + ")"
                                  : std::string("metric, top-down (robomimic dataset_states_to_obs --depth; ") + how + ")";
}

}  // namespace

Episode OpenRobomimicEpisode(const std::string& file, const std::string& demo, const EpisodeOptions& options) {
  Episode episode;
  episode.path = file + "#" + demo;
  episode.layout = EpisodeLayout::kRobomimic;
  auto source = std::make_shared<RobomimicSource>();
  source->file = file;
  episode.intrinsics_source = "camera_info (robomimic)";
  const std::string group = "data/" + demo;
  H5::Exception::dontPrint();
  try {
    const H5::H5File h5(file, H5F_ACC_RDONLY);
    if (!h5.nameExists("data")) {
      throw InputError(file, "data", "robomimic's group of demos (data/demo_N)", "none (not a robomimic file)");
    }
    if (!h5.nameExists(group)) throw InputError(file, group, "a robomimic demo group", "none");
    nlohmann::json info;
    try {
      info = nlohmann::json::parse(StringAttribute(h5.openGroup(group), file + ": " + group, "camera_info"));
    } catch (const nlohmann::json::exception&) {
      throw InputError(file + ": " + group, "camera_info", "JSON", "something else");
    }
    for (const auto& [name, camera_info] : info.items()) {
      if (name.find("eye_in_hand") != std::string::npos) {
        episode.skipped_cameras.push_back(name + " (eye-in-hand: camera_info gives its pose relative to the gripper only)");
        continue;
      }
      AddCamera(h5, group, name, camera_info, source.get(), &episode);
    }
    if (source->cameras.empty()) {
      throw InputError(file + ": " + group, "camera_info", "at least one fixed camera with image and depth", "none");
    }
    SetDepthEncoding(h5, options, source.get(), &episode);
    episode.frame_source = source;
  } catch (const H5::Exception& error) {
    throw InputError(file, "HDF5", "a readable robomimic HDF5 file", error.getDetailMsg());
  }
  return episode;
}

namespace {

bool IsHdf5EpisodePath(const std::string& path) { return ParseDemoPath(path) || IsHdf5FileName(path); }

Episode OpenHdf5EpisodePath(const std::string& path, const EpisodeOptions& options) {
  const std::optional<DemoPath> demo = ParseDemoPath(path);
  if (!demo) throw InputError(path, "episode", "FILE.hdf5#demo_N (a demo of the file)", "no demo named");
  if (!std::filesystem::is_regular_file(demo->file)) {
    throw InputError(demo->file, "file", "a robomimic HDF5 file", "no such file");
  }
  const std::string prefix = "demo_";
  const bool numbered = demo->demo.rfind(prefix, 0) == 0 && demo->demo.size() > prefix.size() &&
                        demo->demo.find_first_not_of("0123456789", prefix.size()) == std::string::npos;
  if (!numbered) throw InputError(path, "episode", "FILE.hdf5#demo_N (N a number)", "'" + demo->demo + "'");
  return OpenRobomimicEpisode(demo->file, demo->demo, options);
}

}  // namespace

EpisodeFormat RobomimicEpisodeFormat() { return {"robomimic", &IsHdf5EpisodePath, &OpenHdf5EpisodePath}; }

RgbdFrame RobomimicSource::Load(const Episode& episode, int camera, int frame_index, bool color,
                                bool depth_wanted) const {
  const Hdf5Camera& source = cameras[static_cast<size_t>(camera)];
  const CameraIntrinsics& intrinsics = episode.rig.cameras[static_cast<size_t>(camera)].intrinsics;
  const int width = intrinsics.width, height = intrinsics.height;
  std::vector<uint8_t> rgb;
  std::vector<float> depth;
  try {
    const H5::H5File h5(file, H5F_ACC_RDONLY);
    const hsize_t f = static_cast<hsize_t>(frame_index);
    if (color) ReadFrame(h5.openDataSet(source.image_dataset), H5::PredType::NATIVE_UINT8, f, &rgb);
    if (depth_wanted) ReadFrame(h5.openDataSet(source.depth_dataset), H5::PredType::NATIVE_FLOAT, f, &depth);
  } catch (const H5::Exception& error) {
    throw InputError(file, source.image_dataset, "readable frames", error.getDetailMsg());
  }
  RgbdFrame frame;
  if (color) {
    frame.color.width = width;
    frame.color.height = height;
    frame.color.rgb.resize(rgb.size());
  }
  if (depth_wanted) {
    frame.depth.width = width;
    frame.depth.height = height;
    frame.depth.data.assign(static_cast<size_t>(width) * height, 0);
  }
  const double max_depth_m = std::numeric_limits<uint16_t>::max() * kDepthScaleM;
  for (int v = 0; v < height; ++v) {
    const int stored_row = source.bottom_up ? height - 1 - v : v;
    if (color) {
      std::copy_n(rgb.begin() + static_cast<ptrdiff_t>(stored_row) * width * 3, width * 3,
                  frame.color.rgb.begin() + static_cast<ptrdiff_t>(v) * width * 3);
    }
    for (int u = 0; depth_wanted && u < width; ++u) {
      double z = depth[static_cast<size_t>(stored_row) * width + u];
      if (source.zbuffer) {
        z = z < 1 ? source.znear_m / (1 - z * (1 - source.znear_m / source.zfar_m)) : 0;
      }
      if (std::isfinite(z) && z > 0 && z < max_depth_m) {
        frame.depth.data[static_cast<size_t>(v) * width + u] = static_cast<uint16_t>(std::lround(z / kDepthScaleM));
      }
    }
  }
  return frame;
}

}  // namespace p4d
