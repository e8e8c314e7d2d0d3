// Test fixture writer: a P4D episode folder as a robomimic HDF5 demo, in one of the layouts p4d reads
// (geometry/episode.h): "metric" (robomimic's dataset_states_to_obs.py --depth: metric depth, rows top-down) or
// "zbuffer" (raw robosuite: normalised z-buffer with the given near and far planes, rows bottom-up); with the
// demo's camera_info attribute (K with robosuite's W / 2 principal point, world_from_camera) and, when the episode
// has them, its states.csv rows as `states`.
// With --model XML, also the model as the demo's `model_file` attribute (robomimic keeps the MJCF text there) and the
// episode's states.csv rows [time, qpos, qvel] as `states`: what `p4d batch --mode replay` replays.
// "libero": LIBERO's layout, `<cam>_rgb` images bottom-up, no depth and no camera_info (give --model).
// Usage: make_robomimic_file EPISODE OUT.hdf5 DEMO metric|zbuffer|libero [NEAR_M FAR_M] [--model XML]
#include <H5Cpp.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/episode.h"

namespace {

void WriteDataset(H5::Group& group, const std::string& name, const std::vector<hsize_t>& dims, const void* data,
                  const H5::PredType& type) {
  // Chunked per frame and gzip-compressed, as robomimic's --compress writes them.
  const H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  std::vector<hsize_t> chunk = dims;
  chunk[0] = 1;
  H5::DSetCreatPropList properties;
  properties.setChunk(static_cast<int>(chunk.size()), chunk.data());
  properties.setDeflate(1);
  group.createDataSet(name, type, space, properties).write(data, type);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fputs("usage: make_robomimic_file EPISODE OUT.hdf5 DEMO metric|zbuffer [NEAR_M FAR_M]\n", stderr);
    return 2;
  }
  const p4d::Episode episode = p4d::OpenEpisode(argv[1]);
  const bool libero = std::string(argv[4]) == "libero";
  const bool zbuffer = std::string(argv[4]) == "zbuffer";
  const bool bottom_up = zbuffer || libero;
  const bool clip_planes = argc > 6 && std::string(argv[5]) != "--model";
  const double near_m = clip_planes ? std::stod(argv[5]) : 0, far_m = clip_planes ? std::stod(argv[6]) : 0;
  H5::H5File file(argv[2], H5F_ACC_TRUNC);
  H5::Group demo = file.createGroup("data").createGroup(argv[3]);
  H5::Group obs = demo.createGroup("obs");
  nlohmann::json camera_info = nlohmann::json::object();
  const hsize_t frames = static_cast<hsize_t>(episode.num_frames());
  for (int c = 0; c < episode.num_cameras(); ++c) {
    const p4d::RigCamera& camera = episode.rig.cameras[c];
    const int w = camera.intrinsics.width, h = camera.intrinsics.height;
    std::vector<uint8_t> rgb;
    std::vector<float> depth;
    for (int f = 0; f < episode.num_frames(); ++f) {
      const p4d::RgbdFrame frame = p4d::LoadFrame(episode, c, f);
      for (int v = 0; v < h; ++v) {
        const int row = bottom_up ? h - 1 - v : v;  // raw robosuite and LIBERO store rows bottom-up
        rgb.insert(rgb.end(), frame.color.rgb.begin() + row * w * 3, frame.color.rgb.begin() + (row + 1) * w * 3);
        for (int u = 0; u < w; ++u) {
          const double z = frame.depth.at(u, row) * camera.depth_scale_m;
          const double d = z > 0 ? (1 - near_m / z) / (1 - near_m / far_m) : 1;  // no depth: the far plane
          depth.push_back(static_cast<float>(zbuffer ? d : z));
        }
      }
    }
    WriteDataset(obs, camera.name + (libero ? "_rgb" : "_image"), {frames, hsize_t(h), hsize_t(w), 3}, rgb.data(),
                 H5::PredType::NATIVE_UINT8);
    if (libero) continue;
    WriteDataset(obs, camera.name + "_depth", {frames, hsize_t(h), hsize_t(w), 1}, depth.data(), H5::PredType::NATIVE_FLOAT);
    const p4d::CameraIntrinsics& k = camera.intrinsics;
    const Eigen::Matrix4d pose = camera.WorldFromCamera(episode.frames[0]).matrix();
    nlohmann::json extrinsics = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) extrinsics.push_back({pose(r, 0), pose(r, 1), pose(r, 2), pose(r, 3)});
    camera_info[camera.name] = {{"intrinsics", {{k.fx, 0, k.cx + 0.5}, {0, k.fy, k.cy + 0.5}, {0, 0, 1}}},
                                {"extrinsics", extrinsics}};
  }
  // The episode's per-frame tables as robomimic's `actions` and `obs/robot0_joint_pos` (the frame column dropped).
  for (const auto& [csv, dataset] : {std::pair<std::string, std::string>{"actions.csv", "actions"},
                                     {"proprio.csv", "obs/robot0_joint_pos"}}) {
    std::ifstream in(std::string(argv[1]) + "/" + csv);
    std::vector<float> values;
    hsize_t rows = 0, width = 0;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream cells(line);
      std::vector<float> row;
      for (std::string cell; std::getline(cells, cell, ',');) row.push_back(std::stof(cell));
      values.insert(values.end(), row.begin() + 1, row.end());
      width = row.size() - 1;
      ++rows;
    }
    if (rows > 0) WriteDataset(demo, dataset, {rows, width}, values.data(), H5::PredType::NATIVE_FLOAT);
  }
  const std::string text = camera_info.dump(4);
  const H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  if (!libero) demo.createAttribute("camera_info", type, H5::DataSpace(H5S_SCALAR)).write(type, text);
  for (int i = 5; i + 1 < argc; ++i) {
    if (std::string(argv[i]) != "--model") continue;
    std::ifstream model(argv[i + 1]);
    const std::string xml((std::istreambuf_iterator<char>(model)), std::istreambuf_iterator<char>());
    demo.createAttribute("model_file", type, H5::DataSpace(H5S_SCALAR)).write(type, xml);
    std::ifstream states(std::string(argv[1]) + "/states.csv");
    std::vector<double> values;
    hsize_t rows = 0, width = 0;
    for (std::string line; std::getline(states, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream cells(line);
      width = 0;
      for (std::string cell; std::getline(cells, cell, ','); ++width) values.push_back(std::stod(cell));
      ++rows;
    }
    const hsize_t dims[2] = {rows, width};
    demo.createDataSet("states", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, dims))
        .write(values.data(), H5::PredType::NATIVE_DOUBLE);
  }
  return 0;
}
