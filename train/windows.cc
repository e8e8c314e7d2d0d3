#include "train/windows.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <H5Cpp.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/random.h"
#include "core/text_lines.h"
#include "geometry/episode.h"
#include "geometry/image.h"
#include "tracks/h5_output.h"
#include "tracks/tracks.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace fs = std::filesystem;

void WindowOptions::Check() const { CheckFields(*this, "WindowOptions"); }

std::vector<int32_t> SelectTrackIds(const std::vector<int32_t>& candidates, int num_points, uint64_t seed) {
  P4D_CHECK(!candidates.empty(), "no candidates");
  Random random{seed};
  const uint64_t n = candidates.size();
  std::vector<int32_t> ids = candidates;
  if (n >= static_cast<uint64_t>(num_points)) {
    for (uint64_t i = 0; i < static_cast<uint64_t>(num_points); ++i) {
      std::swap(ids[i], ids[i + random.Next() % (n - i)]);
    }
    ids.resize(num_points);
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  while (ids.size() < static_cast<size_t>(num_points)) ids.push_back(candidates[random.Next() % n]);
  return ids;
}

std::vector<float> ReadFrameTable(const std::string& path, const std::vector<int64_t>& frame_numbers, int* width) {
  if (!fs::exists(path)) throw InputError(path, "file", "a per-frame table", "no such file");
  std::map<int64_t, size_t> row_of_frame;
  for (size_t i = 0; i < frame_numbers.size(); ++i) row_of_frame[frame_numbers[i]] = i;
  int columns = -1;
  std::vector<float> table;
  std::vector<bool> seen(frame_numbers.size(), false);
  ForEachDataLine(path, [&](int line_number, const std::string& line) {
    const std::string where = "line " + std::to_string(line_number);
    std::vector<double> values = ParseNumbers(path, line_number, line);
    for (double v : values) {
      if (!std::isfinite(v)) throw InputError(path, where, "finite values", std::to_string(v));
    }
    const double frame_value = values.front();  // ForEachDataLine passes lines with content
    values.erase(values.begin());
    if (columns < 0) {
      columns = static_cast<int>(values.size());
      table.assign(frame_numbers.size() * columns, 0.0f);
    } else if (static_cast<int>(values.size()) != columns) {
      throw InputError(path, where, std::to_string(columns) + " values after the frame number (as the first row)",
                       std::to_string(values.size()));
    }
    const auto frame = static_cast<int64_t>(frame_value);
    const auto it = row_of_frame.find(frame);
    if (it == row_of_frame.end() || frame_value != static_cast<double>(frame)) {
      throw InputError(path, where, "a frame number of the episode", "'" + std::to_string(frame_value) + "'");
    }
    if (seen[it->second]) throw InputError(path, where, "one row per frame", "frame " + std::to_string(frame) + " again");
    seen[it->second] = true;
    for (int c = 0; c < columns; ++c) table[it->second * columns + c] = static_cast<float>(values[c]);
  });
  if (columns < 0) throw InputError(path, "rows", "one row per frame", "none");
  for (size_t i = 0; i < seen.size(); ++i) {
    if (!seen[i]) throw InputError(path, "rows", "a row for every frame", "none for frame " + std::to_string(frame_numbers[i]));
  }
  *width = columns;
  return table;
}

// robomimic episodes ("FILE.hdf5#demo_N"): a [T, width] dataset of the demo (`actions`, `obs/robot0_joint_pos`) as
// a per-frame table; empty with width 0 when `optional` and absent.
std::vector<float> ReadDemoTable(const std::string& episode, const std::string& dataset_name, int num_frames,
                                 bool optional, int* width) {
  const DemoPath demo = *ParseDemoPath(episode);
  const std::string& file = demo.file;
  const std::string name = "data/" + demo.demo + "/" + dataset_name;
  *width = 0;
  H5::Exception::dontPrint();
  try {
    const H5::H5File h5(file, H5F_ACC_RDONLY);
    if (!h5.nameExists(name)) {
      if (optional) return {};
      throw InputError(file, name, "the demo's per-step table", "none");
    }
    const H5::DataSet dataset = h5.openDataSet(name);
    const H5::DataSpace space = dataset.getSpace();
    hsize_t dims[2] = {0, 0};
    if (space.getSimpleExtentNdims() != 2) throw InputError(file, name, "shape [T, width]", "another rank");
    space.getSimpleExtentDims(dims);
    if (dims[0] != static_cast<hsize_t>(num_frames)) {
      throw InputError(file, name, std::to_string(num_frames) + " rows (one per frame)", std::to_string(dims[0]));
    }
    std::vector<float> table(dims[0] * dims[1]);
    dataset.read(table.data(), H5::PredType::NATIVE_FLOAT);
    for (float v : table) {
      if (!std::isfinite(v)) throw InputError(file, name, "finite values", std::to_string(v));
    }
    *width = static_cast<int>(dims[1]);
    return table;
  } catch (const H5::Exception& error) {
    throw InputError(file, name, "a readable dataset", error.getDetailMsg());
  }
}

namespace {

bool InPointSet(uint8_t label, PointSet point_set) {
  const bool robot = label == static_cast<uint8_t>(PointLabel::kRobot);
  switch (point_set) {
    case PointSet::kRobot: return robot;
    case PointSet::kScene: return !robot;
    case PointSet::kAll: return true;
  }
  return true;
}

EpisodeWindows LoadEpisode(const WindowSource& source, const WindowOptions& options, std::vector<std::string>* cameras) {
  EpisodeWindows out;
  out.episode = source.episode;
  out.tracks = source.tracks.empty() ? (fs::path(source.episode) / "tracks.h5").string() : source.tracks;
  const Episode episode = OpenEpisode(source.episode);
  Tracks tracks;
  try {
    tracks = ReadTracks(out.tracks);
  } catch (const InputError& error) {
    throw InputError("episode " + source.episode + ": " + error.what());
  }
  const int T = tracks.num_frames;
  if (T != episode.num_frames()) {
    throw InputError(out.tracks, "points", std::to_string(episode.num_frames()) + " frames (as episode " +
                                               source.episode + ")", std::to_string(T));
  }
  if (!tracks.frame_numbers.empty() && tracks.frame_numbers != episode.frames) {
    throw InputError(out.tracks, "frame_numbers", "the frame numbers of episode " + source.episode, "others");
  }
  if (T < options.horizon + 1) {
    throw InputError(out.tracks, "points", "at least horizon + 1 = " + std::to_string(options.horizon + 1) + " frames",
                     std::to_string(T));
  }
  out.num_frames = T;
  out.frame_numbers = episode.frames;

  std::vector<int32_t> candidates;
  for (int n = 0; n < tracks.num_points; ++n) {
    if (InPointSet(tracks.label[n], options.point_set)) candidates.push_back(n);
  }
  if (candidates.empty()) {
    const std::string point_set = ChoiceName(PointSetChoices(), options.point_set);
    throw InputError(out.tracks, "label", "tracks in point set '" + point_set + "'", "none");
  }
  out.track_ids = SelectTrackIds(candidates, options.num_points, options.seed);
  out.num_distinct_tracks = static_cast<int>(std::set<int32_t>(out.track_ids.begin(), out.track_ids.end()).size());
  const int Np = options.num_points, D = options.point_dim();
  out.hidden_points_counted = options.hidden_points == HiddenPoints::kCount ||
                              (options.hidden_points == HiddenPoints::kAuto && tracks.metadata.hidden_positions_exact);
  const bool count_hidden = out.hidden_points_counted;
  out.points.resize(static_cast<size_t>(T) * Np * D);
  out.usable.resize(static_cast<size_t>(T) * Np);
  for (int i = 0; i < Np; ++i) out.labels.push_back(tracks.label[out.track_ids[i]]);

  if (D == 3) {
    for (int t = 0; t < T; ++t) {
      for (int i = 0; i < Np; ++i) {
        const int n = out.track_ids[i];
        for (int d = 0; d < 3; ++d) out.points[(static_cast<size_t>(t) * Np + i) * 3 + d] = tracks.point(t, n)[d];
        out.usable[static_cast<size_t>(t) * Np + i] = count_hidden || tracks.is_visible(t, n);
      }
    }
  } else {
    const RigCamera* camera = episode.rig.Find(options.track_2d_camera);
    if (camera == nullptr) {
      throw InputError(source.episode + "/rig.yaml", "cameras", "a camera named '" + options.track_2d_camera +
                                                                     "' (WindowOptions.track_2d_camera)", "none");
    }
    int camera_in_tracks = -1;
    for (size_t c = 0; c < tracks.camera_names.size(); ++c) {
      if (tracks.camera_names[c] == options.track_2d_camera) camera_in_tracks = static_cast<int>(c);
    }
    const double scale = 1.0 / std::max(camera->intrinsics.width, camera->intrinsics.height);
    for (int t = 0; t < T; ++t) {
      const Eigen::Isometry3d camera_from_world = camera->WorldFromCamera(episode.frames[t]).inverse();
      for (int i = 0; i < Np; ++i) {
        const int n = out.track_ids[i];
        const Eigen::Vector3d point_in_camera = camera_from_world * tracks.point(t, n).cast<double>();
        Eigen::Vector2d pixel(0, 0);
        bool inside = point_in_camera.z() > 1e-6;
        if (inside) {
          pixel = camera->intrinsics.Project(point_in_camera);
          inside = pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() <= camera->intrinsics.width - 0.5 &&
                   pixel.y() <= camera->intrinsics.height - 0.5;
        }
        bool seen = camera_in_tracks >= 0 ? tracks.is_visible_in(camera_in_tracks, t, n) : tracks.is_visible(t, n);
        for (int d = 0; d < 2; ++d) out.points[(static_cast<size_t>(t) * Np + i) * 2 + d] = static_cast<float>(pixel[d] * scale);
        out.usable[static_cast<size_t>(t) * Np + i] = inside && (count_hidden || seen);
      }
    }
  }

  if (cameras->empty()) {
    for (const RigCamera& camera : episode.rig.cameras) cameras->push_back(camera.name);
  }
  const int C = static_cast<int>(cameras->size()), w = options.image_width, h = options.image_height;
  std::vector<int> camera_index;
  for (const std::string& name : *cameras) {
    int index = -1;
    for (int c = 0; c < episode.num_cameras(); ++c) {
      if (episode.rig.cameras[c].name == name) index = c;
    }
    if (index < 0) {
      throw InputError(source.episode + "/rig.yaml", "cameras",
                       "observation camera '" + name + "' (as in the first episode or WindowOptions.cameras)", "none");
    }
    camera_index.push_back(index);
  }
  out.images.resize(static_cast<size_t>(T) * C * 3 * w * h);
  for (int t = 0; t < T; ++t) {
    for (int c = 0; c < C; ++c) {
      ColorImage color = LoadFrameColor(episode, camera_index[c], t);
      cv::Mat full(color.height, color.width, CV_8UC3, color.rgb.data()), small;
      cv::resize(full, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
      uint8_t* dst = &out.images[(static_cast<size_t>(t) * C + c) * 3 * w * h];
      for (int y = 0; y < h; ++y) {
        const uint8_t* row = small.ptr<uint8_t>(y);
        for (int x = 0; x < w; ++x) {
          for (int k = 0; k < 3; ++k) dst[(static_cast<size_t>(k) * h + y) * w + x] = row[3 * x + k];
        }
      }
    }
  }
  return out;
}

}  // namespace

WindowDataset WindowDataset::Load(const std::vector<WindowSource>& sources, const WindowOptions& options,
                                  Progress* progress) {
  options.Check();
  if (sources.empty()) throw InputError("WindowDataset: no episodes given");
  WindowDataset dataset;
  dataset.options_ = options;
  ProgressStart(progress, "load episodes", static_cast<int64_t>(sources.size()));
  for (size_t e = 0; e < sources.size(); ++e) {
    EpisodeWindows episode = LoadEpisode(sources[e], options, &dataset.options_.cameras);
    const fs::path folder(sources[e].episode);
    int action_dim = 0, proprio_dim = 0;
    if (ParseDemoPath(sources[e].episode)) {
      episode.actions = ReadDemoTable(sources[e].episode, "actions", episode.num_frames, false, &action_dim);
      episode.proprio = ReadDemoTable(sources[e].episode, "obs/robot0_joint_pos", episode.num_frames, true, &proprio_dim);
    } else {
      episode.actions = ReadFrameTable((folder / "actions.csv").string(), episode.frame_numbers, &action_dim);
      if (fs::exists(folder / "proprio.csv")) {
        episode.proprio = ReadFrameTable((folder / "proprio.csv").string(), episode.frame_numbers, &proprio_dim);
      }
    }
    if (e == 0) {
      dataset.action_dim_ = action_dim;
      dataset.proprio_dim_ = proprio_dim;
    } else if (action_dim != dataset.action_dim_) {
      throw InputError((folder / "actions.csv").string(), "columns",
                       std::to_string(dataset.action_dim_) + " action values (as the first episode)",
                       std::to_string(action_dim));
    } else if (proprio_dim != dataset.proprio_dim_) {
      throw InputError((folder / "proprio.csv").string(), "columns",
                       std::to_string(dataset.proprio_dim_) + " proprio values (as the first episode)",
                       std::to_string(proprio_dim));
    }
    for (int t = 0; t < episode.num_frames; ++t) dataset.index_.emplace_back(static_cast<int>(e), t);
    dataset.episodes_.push_back(std::move(episode));
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  return dataset;
}

void WindowDataset::Get(int i, Window* window) const {
  P4D_CHECK(i >= 0 && i < size(), "window index out of range");
  const auto [e, t] = index_[i];
  const EpisodeWindows& ep = episodes_[e];
  const int T = ep.num_frames, H = options_.horizon, Np = options_.num_points, D = options_.point_dim();
  const int C = num_cameras(), w = options_.image_width, h = options_.image_height;
  const int A = action_dim_, P = proprio_dim_;
  window->episode = e;
  window->frame_index = t;
  window->frame_number = ep.frame_numbers[t];
  auto point = [&](int frame, int n) { return &ep.points[(static_cast<size_t>(frame) * Np + n) * D]; };
  auto usable = [&](int frame, int n) { return ep.usable[static_cast<size_t>(frame) * Np + n] != 0; };
  window->points.assign(point(t, 0), point(t, 0) + static_cast<size_t>(Np) * D);
  window->targets.assign(static_cast<size_t>(H) * Np * D, 0.0f);
  window->target_mask.assign(static_cast<size_t>(H) * Np, 0.0f);
  if (options_.target == DisplacementTarget::kSteps) {
    for (int k = 0; k < H; ++k) {
      const int tau = t + k;
      if (tau + 1 >= T) break;
      for (int n = 0; n < Np; ++n) {
        if (!usable(tau, n) || !usable(tau + 1, n)) continue;
        window->target_mask[static_cast<size_t>(k) * Np + n] = 1;
        for (int d = 0; d < D; ++d) {
          window->targets[(static_cast<size_t>(k) * Np + n) * D + d] = point(tau + 1, n)[d] - point(tau, n)[d];
        }
      }
    }
  } else {
    const int end = std::min(t + H, T - 1);
    if (end > t) {
      for (int n = 0; n < Np; ++n) {
        if (!usable(t, n) || !usable(end, n)) continue;
        window->target_mask[static_cast<size_t>(H - 1) * Np + n] = 1;
        for (int d = 0; d < D; ++d) {
          window->targets[(static_cast<size_t>(H - 1) * Np + n) * D + d] = point(end, n)[d] - point(t, n)[d];
        }
      }
    }
  }
  const size_t image_size = static_cast<size_t>(C) * 3 * w * h;
  window->images.assign(ep.images.begin() + t * image_size, ep.images.begin() + (t + 1) * image_size);
  window->proprio.assign(ep.proprio.begin() + static_cast<size_t>(t) * P, ep.proprio.begin() + static_cast<size_t>(t + 1) * P);
  window->actions.resize(static_cast<size_t>(H) * A);
  window->action_mask.assign(H, 0.0f);
  for (int k = 0; k < H; ++k) {
    const int tau = std::min(t + k, T - 1);
    window->action_mask[k] = t + k < T ? 1.0f : 0.0f;
    std::copy_n(&ep.actions[static_cast<size_t>(tau) * A], A, &window->actions[static_cast<size_t>(k) * A]);
  }
}

void WriteWindows(const WindowDataset& dataset, const std::vector<int>& indices, const std::string& path) {
  const WindowOptions& o = dataset.options();
  const hsize_t W = indices.size(), H = o.horizon, N = o.num_points, D = o.point_dim();
  const hsize_t A = dataset.action_dim(), P = dataset.proprio_dim();
  std::vector<int32_t> episode, frame_index, track_ids;
  std::vector<int64_t> frame_number;
  std::vector<float> points, targets, target_mask, actions, action_mask, proprio;
  Window window;
  for (int i : indices) {
    if (i < 0 || i >= dataset.size()) {
      throw InputError(path, "windows", "indices in [0, " + std::to_string(dataset.size()) + ")", std::to_string(i));
    }
    dataset.Get(i, &window);
    episode.push_back(window.episode);
    frame_index.push_back(window.frame_index);
    frame_number.push_back(window.frame_number);
    const std::vector<int32_t>& ids = dataset.episodes()[window.episode].track_ids;
    track_ids.insert(track_ids.end(), ids.begin(), ids.end());
    points.insert(points.end(), window.points.begin(), window.points.end());
    targets.insert(targets.end(), window.targets.begin(), window.targets.end());
    target_mask.insert(target_mask.end(), window.target_mask.begin(), window.target_mask.end());
    actions.insert(actions.end(), window.actions.begin(), window.actions.end());
    action_mask.insert(action_mask.end(), window.action_mask.begin(), window.action_mask.end());
    proprio.insert(proprio.end(), window.proprio.begin(), window.proprio.end());
  }
  H5Output file(path);
  // Uncompressed: the training loader reads windows at random.
  file.WriteDataset("episode", H5T_NATIVE_INT32, H5T_NATIVE_INT32, episode.data(), {W}, false);
  file.WriteDataset("frame_index", H5T_NATIVE_INT32, H5T_NATIVE_INT32, frame_index.data(), {W}, false);
  file.WriteDataset("frame_number", H5T_NATIVE_INT64, H5T_NATIVE_INT64, frame_number.data(), {W}, false);
  file.WriteDataset("track_ids", H5T_NATIVE_INT32, H5T_NATIVE_INT32, track_ids.data(), {W, N}, false);
  file.WriteDataset("points", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, points.data(), {W, N, D}, false);
  file.WriteDataset("targets", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, targets.data(), {W, H, N, D}, false);
  file.WriteDataset("target_mask", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, target_mask.data(), {W, H, N}, false);
  file.WriteDataset("actions", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, actions.data(), {W, H, A}, false);
  file.WriteDataset("action_mask", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, action_mask.data(), {W, H}, false);
  file.WriteDataset("proprio", H5T_NATIVE_FLOAT, H5T_NATIVE_FLOAT, proprio.data(), {W, P}, false);
  std::string paths;
  for (const EpisodeWindows& e : dataset.episodes()) paths += (paths.empty() ? "" : "\n") + e.episode;
  file.WriteStringAttribute("episode_paths", paths);
  file.Commit();
}

}  // namespace p4d
