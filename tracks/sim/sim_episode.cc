#include "tracks/sim/sim_episode.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/folder_claim.h"
#include "core/random.h"
#include "geometry/frame_name.h"
#include "geometry/masks_file.h"
#include "tracks/sim/sim_internal.h"

namespace p4d {
namespace fs = std::filesystem;

// The nested structs first, so that a field out of range is named by its own struct; then the fields of its own.
void SimEpisodeOptions::Check() const {
  render.Check();
  frames.Check();
  sensor.Check();
  CheckFields(*this, "SimEpisodeOptions");
}

void ApplySensorModel(const SimSensorOptions& options, int frame, int camera, SimImages* images) {
  if (!options.enabled()) return;
  const int width = images->width, height = images->height;
  Random random{options.noise_seed ^ (0x9E3779B97F4A7C15ull * (static_cast<uint64_t>(frame) * 64 + camera + 1))};
  if (options.depth_edge_holes_px > 0) {
    std::vector<uint8_t> edge(images->depth_m.size(), 0);
    auto z = [&](int u, int v) { return images->depth_m[static_cast<size_t>(v) * width + u]; };
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const float here = z(u, v);
        bool is_edge = false;
        if (u + 1 < width) is_edge |= std::abs(z(u + 1, v) - here) > options.depth_edge_jump_m;
        if (v + 1 < height) is_edge |= std::abs(z(u, v + 1) - here) > options.depth_edge_jump_m;
        if (is_edge) edge[static_cast<size_t>(v) * width + u] = 1;
      }
    }
    cv::Mat mask(height, width, CV_8UC1, edge.data());
    const int size = 2 * options.depth_edge_holes_px + 1;
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(size, size)));
    for (size_t i = 0; i < edge.size(); ++i) {
      if (edge[i]) images->depth_m[i] = 0;
    }
  }
  if (options.depth_noise_at_1m_m > 0) {
    for (float& z : images->depth_m) {
      if (z > 0) z = std::max(0.0f, static_cast<float>(z + options.depth_noise_at_1m_m * z * z * random.Normal()));
    }
  }
  if (options.depth_quantisation_at_1m_m > 0) {  // after the noise: the sensor reports quantised disparities
    const double c = options.depth_quantisation_at_1m_m;
    for (float& z : images->depth_m) {
      if (z > 0) z = static_cast<float>(1.0 / (c * std::max(1.0, std::round(1.0 / (c * z)))));
    }
  }
  if (options.blur_sigma_px > 0) {
    cv::Mat rgb(height, width, CV_8UC3, images->color.rgb.data());
    cv::GaussianBlur(rgb, rgb, cv::Size(0, 0), options.blur_sigma_px);
  }
  if (options.color_noise > 0) {
    for (uint8_t& value : images->color.rgb) {
      value = static_cast<uint8_t>(std::clamp(std::lround(value + options.color_noise * random.Normal()), 0L, 255L));
    }
  }
}

namespace {

// "png" or "jpg": the colour images' file extension.
std::string ImageExtension(SimImageFormat format) { return ChoiceName(kSimImageFormatChoices, format); }

// FNV-1a over bytes: the fingerprint of what an episode folder was rendered from.
uint64_t Fnv1a(const void* data, size_t size, uint64_t hash) {
  const auto* bytes = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 0x100000001B3ull;
  return hash;
}

std::string Fingerprint(const SimStateSequence& states, const SimEpisodeOptions& options,
                        const std::vector<std::string>& cameras) {
  std::ostringstream text;
  text.precision(17);
  text << "render " << options.render.width << 'x' << options.render.height << " scale "
       << options.render.depth_scale_m << " groups";
  for (int g : options.render.geom_groups) text << ' ' << g;
  text << "\nframes " << options.frames.first_state << ' ' << options.frames.state_stride << ' '
       << options.frames.max_frames << "\nlabels '" << options.labels.robot_root_body << "' '"
       << options.labels.robot_prefix << "'\nimages " << ImageExtension(options.image_format) << ' '
       << options.jpeg_quality << "\nsensor " << options.sensor.depth_noise_at_1m_m << ' ' << options.sensor.depth_edge_holes_px << ' '
       << options.sensor.depth_edge_jump_m << ' ' << options.sensor.color_noise << ' '
       << options.sensor.blur_sigma_px << ' ' << options.sensor.noise_seed;
  // Options added later enter the fingerprint only when used, so folders rendered before them still resume. The PNG
  // level never does: it changes the files' bytes, not their pixels.
  if (options.sensor.depth_quantisation_at_1m_m > 0) text << " quantisation " << options.sensor.depth_quantisation_at_1m_m;
  text << "\ncameras";
  for (const std::string& c : cameras) text << ' ' << c;
  uint64_t hash = 0xCBF29CE484222325ull;
  hash = Fnv1a(states.time_s.data(), states.time_s.size() * sizeof(double), hash);
  hash = Fnv1a(states.qpos.data(), states.qpos.size() * sizeof(double), hash);
  char hex[32];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(hash));
  text << "\nstates " << states.size() << ' ' << hex << '\n';
  return text.str();
}

// proprio.csv (robot joint positions per frame) and actions.csv (the states' own actions when they have them,
// otherwise the robot joint positions of the next frame: joint position targets). docs/formats.md.
void WriteRobotTables(const SimModel& model, const SimStateSequence& states, const std::vector<int>& state_of_frame,
                      const std::vector<PointLabel>& body_labels, const std::string& folder) {
  const mjModel* m = model.impl().model;
  std::vector<int> joints;
  for (int j = 0; j < m->njnt; ++j) {
    const bool one_dof = m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE;
    if (one_dof && body_labels[m->jnt_bodyid[j]] == PointLabel::kRobot) joints.push_back(j);
  }
  const int num_frames = static_cast<int>(state_of_frame.size());
  auto joint_header = [&](const char* what) {
    std::string header = std::string("# ") + what + "\n# frame";
    for (int j : joints) header += ", " + model.joint_name(j);
    return header + "\n";
  };
  auto joint_row = [&](int frame, int state) {
    std::ostringstream row;
    row.precision(17);
    row << frame;
    for (int j : joints) row << ", " << states.qpos[static_cast<size_t>(state) * states.nq + m->jnt_qposadr[j]];
    row << '\n';
    return row.str();
  };
  if (!joints.empty()) {
    std::string proprio = joint_header("robot joint positions (rad or m) at each frame");
    for (int f = 0; f < num_frames; ++f) proprio += joint_row(f, state_of_frame[f]);
    WriteFileAtomically((fs::path(folder) / "proprio.csv").string(), proprio);
  }
  if (states.action_dim > 0) {
    std::ostringstream actions;
    actions.precision(17);
    actions << "# actions of the source demo at each frame\n# frame";
    for (int a = 0; a < states.action_dim; ++a) actions << ", a" << a;
    actions << '\n';
    for (int f = 0; f < num_frames; ++f) {
      actions << f;
      for (int a = 0; a < states.action_dim; ++a) {
        actions << ", " << states.actions[static_cast<size_t>(state_of_frame[f]) * states.action_dim + a];
      }
      actions << '\n';
    }
    WriteFileAtomically((fs::path(folder) / "actions.csv").string(), actions.str());
  } else if (!joints.empty()) {
    std::string actions = joint_header("joint position targets: the robot joint positions of the next frame");
    for (int f = 0; f < num_frames; ++f) actions += joint_row(f, state_of_frame[std::min(f + 1, num_frames - 1)]);
    WriteFileAtomically((fs::path(folder) / "actions.csv").string(), actions);
  }
}

}  // namespace

SimEpisodeSummary RunSimulateRender(SimModel* model, const SimStateSequence& states, const std::string& folder,
                                    const SimEpisodeOptions& options, Progress* progress) {
  options.Check();
  const std::vector<int> state_of_frame = options.frames.StateIndices(states.size());
  const std::vector<int> cameras = ResolveCameras(*model, options.cameras);
  const std::vector<PointLabel> body_labels = BodyLabels(*model, options.labels);
  const int num_frames = static_cast<int>(state_of_frame.size());
  std::vector<std::string> names;
  for (int c : cameras) names.push_back(model->camera_name(c));

  fs::create_directories(folder);
  ClaimFolder(folder, ".p4d_render", Fingerprint(states, options, names),
              "an episode rendered from other states or options", "a rendered episode");

  SimEpisodeSummary summary;
  summary.num_frames = num_frames;
  summary.cameras = names;
  SimRenderer renderer(model, options.render);
  const int num_cameras = static_cast<int>(cameras.size());
  std::vector<std::vector<Eigen::Isometry3d>> poses(num_cameras);
  std::vector<double> valid(num_cameras, 0);
  std::vector<int> views(num_cameras, 0);
  for (const std::string& name : names) {
    for (const char* kind : {"rgb", "depth", "mask"}) fs::create_directories(fs::path(folder) / name / kind);
  }
  const double max_units = 65535.0;
  const std::string rgb_extension = ImageExtension(options.image_format);
  double render_seconds = 0;
  int renders = 0;
  ProgressStart(progress, "render", num_frames);
  for (int f = 0; f < num_frames; ++f) {
    model->SetState(states, state_of_frame[f]);
    const std::string stem = FrameFileName(f, "");
    bool rendered_frame = false;
    for (int k = 0; k < num_cameras; ++k) {
      poses[k].push_back(renderer.WorldFromCamera(cameras[k]));
      const fs::path camera_folder = fs::path(folder) / names[k];
      const fs::path rgb_path = camera_folder / "rgb" / (stem + "." + rgb_extension);
      const fs::path depth_path = camera_folder / "depth" / (stem + ".png");
      const fs::path mask_path = camera_folder / "mask" / (stem + ".png");
      if (fs::exists(rgb_path) && fs::exists(depth_path) && fs::exists(mask_path)) {
        // Kept from an interrupted run: its depth still counts in the summary, as if rendered now.
        const DepthImage kept = LoadDepthImage(depth_path.string());
        valid[k] += static_cast<double>(std::count_if(kept.data.begin(), kept.data.end(),
                                                      [](uint16_t units) { return units != 0; })) / kept.data.size();
        ++views[k];
        continue;
      }
      const auto start = std::chrono::steady_clock::now();
      SimImages images = renderer.Render(cameras[k]);
      render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ++renders;
      rendered_frame = true;
      ApplySensorModel(options.sensor, f, k, &images);

      DepthImage depth;
      depth.width = images.width;
      depth.height = images.height;
      depth.data.resize(images.depth_m.size());
      LabelImage mask;
      mask.width = images.width;
      mask.height = images.height;
      mask.data.resize(images.geom.size());
      int64_t valid_pixels = 0;
      for (size_t i = 0; i < images.depth_m.size(); ++i) {
        const double units = std::round(images.depth_m[i] / options.render.depth_scale_m);
        depth.data[i] = units > 0 && units <= max_units ? static_cast<uint16_t>(units) : 0;
        valid_pixels += depth.data[i] != 0;
        const int geom = images.geom[i];
        if (geom >= 0) {
          const int body = model->impl().model->geom_bodyid[geom];
          if (body_labels[body] != PointLabel::kBackground) mask.data[i] = static_cast<uint16_t>(body + 1);
        }
      }
      valid[k] += static_cast<double>(valid_pixels) / images.depth_m.size();
      ++views[k];
      if (options.image_format == SimImageFormat::kJpg) {
        SaveColorJpeg(images.color, rgb_path.string(), options.jpeg_quality);
      } else {
        SaveColorPng(images.color, rgb_path.string(), options.png.png_compression);
      }
      SaveDepthPng(depth, depth_path.string(), options.png.png_compression);
      SaveLabelPng(mask, mask_path.string(), options.png.png_compression);
    }
    summary.frames_rendered += rendered_frame;
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  summary.ms_per_render = renders > 0 ? 1000.0 * render_seconds / renders : 0;
  for (int k = 0; k < num_cameras; ++k) {
    summary.depth_valid_fraction.push_back(views[k] > 0 ? valid[k] / views[k] : 0);
  }

  // masks.yaml: what each mask value is.
  MasksFile masks;
  for (int b = 0; b < model->num_bodies(); ++b) {
    if (body_labels[b] == PointLabel::kBackground) continue;
    P4D_CHECK(body_labels[b] == PointLabel::kRobot || body_labels[b] == PointLabel::kObject,
              "drawn bodies are robot or object");
    masks.values.push_back(
        {b + 1, body_labels[b] == PointLabel::kRobot ? MaskLabel::kRobot : MaskLabel::kObject, model->body_name(b)});
  }
  WriteMasksFile(masks, (fs::path(folder) / "masks.yaml").string());

  std::ostringstream timestamps;
  timestamps.precision(17);
  timestamps << "# frame seconds\n";
  for (int f = 0; f < num_frames; ++f) timestamps << f << ' ' << states.time_s[state_of_frame[f]] << '\n';
  WriteFileAtomically((fs::path(folder) / "timestamps.txt").string(), timestamps.str());

  WriteRobotTables(*model, states, state_of_frame, body_labels, folder);

  Rig rig;
  for (int k = 0; k < num_cameras; ++k) {
    rig.cameras.push_back(MakeSimRigCamera(names[k], renderer.Intrinsics(cameras[k]), options.render.depth_scale_m,
                                           poses[k]));
    summary.camera_moving.push_back(rig.cameras.back().is_moving());
  }
  WriteRig(rig, (fs::path(folder) / "rig.yaml").string());
  return summary;
}

}  // namespace p4d
