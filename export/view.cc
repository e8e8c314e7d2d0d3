#include "export/view.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <ostream>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/camera.h"

namespace p4d {
namespace {

constexpr double kInt16Range = 32000;  // quantised coordinates use [-32000, 32000] of int16
constexpr size_t kAlignment = 4;       // Float32Array views need 4-byte aligned offsets

// Base64 of `in` (`size` bytes) appended to *encoded; '=' padding only when `size` is not a multiple of 3 (the last
// chunk).
void AppendBase64(const char* in, size_t size, std::string* encoded) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t a = static_cast<uint8_t>(in[i]), b = i + 1 < size ? static_cast<uint8_t>(in[i + 1]) : 0,
                   c = i + 2 < size ? static_cast<uint8_t>(in[i + 2]) : 0;
    const uint32_t triple = (a << 16) | (b << 8) | c;
    *encoded += kTable[(triple >> 18) & 63];
    *encoded += kTable[(triple >> 12) & 63];
    *encoded += i + 1 < size ? kTable[(triple >> 6) & 63] : '=';
    *encoded += i + 2 < size ? kTable[triple & 63] : '=';
  }
}

// The embedded arrays, appended one after another to an anonymous temporary file (not held in memory: a long
// episode's cloud and tracks are tens of MB); each part's offset and element count go into the page's JSON.
class Blob {
 public:
  Blob() : file_(std::tmpfile()) {
    if (file_ == nullptr) throw InputError("view: a temporary file for the page's data could not be created");
  }
  ~Blob() { std::fclose(file_); }
  Blob(const Blob&) = delete;
  Blob& operator=(const Blob&) = delete;

  template <typename T>
  nlohmann::json Add(const std::vector<T>& values) {
    static const char kZeros[kAlignment] = {};
    const size_t padding = (kAlignment - size_ % kAlignment) % kAlignment;
    Write(kZeros, padding);
    const size_t offset = size_;
    Write(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    return {{"offset", offset}, {"count", values.size()}};
  }
  size_t size() const { return size_; }

  // The whole blob base64-encoded to `out`, a chunk at a time (a multiple of 3 bytes, so no padding inside).
  void WriteBase64(std::ostream* out) {
    constexpr size_t kChunkBytes = 3 << 16;
    std::vector<char> chunk(kChunkBytes);
    std::string encoded;
    std::rewind(file_);
    for (size_t done = 0; done < size_;) {
      const size_t want = std::min(kChunkBytes, size_ - done);
      if (std::fread(chunk.data(), 1, want, file_) != want) {
        throw InputError("view: the page's data could not be read back from its temporary file");
      }
      encoded.clear();
      AppendBase64(chunk.data(), want, &encoded);
      out->write(encoded.data(), static_cast<std::streamsize>(encoded.size()));
      done += want;
    }
  }

 private:
  void Write(const char* bytes, size_t count) {
    if (count > 0 && std::fwrite(bytes, 1, count, file_) != count) {
      throw InputError("view: the page's data could not be written to its temporary file (disk full?)");
    }
    size_ += count;
  }

  std::FILE* file_;
  size_t size_ = 0;
};

// Origin and scale quantising coordinates between `low` and `high` into int16.
struct Quantiser {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double scale = 1e-4;
  Quantiser(const Eigen::Vector3d& low, const Eigen::Vector3d& high) {
    origin = (low + high) / 2;
    scale = std::max(1e-6, (high - low).maxCoeff() / 2 / kInt16Range);
  }
  void Put(const Eigen::Vector3d& p, std::vector<int16_t>* out) const {
    for (int k = 0; k < 3; ++k) {
      const double q = std::round((p[k] - origin[k]) / scale);
      out->push_back(static_cast<int16_t>(std::clamp(q, -kInt16Range, kInt16Range)));
    }
  }
  bool Contains(const Eigen::Vector3d& p) const {
    return ((p - origin).cwiseAbs() / scale).maxCoeff() <= kInt16Range;
  }
  nlohmann::json Json() const { return {{"origin", {origin.x(), origin.y(), origin.z()}}, {"scale", scale}}; }
};

struct Bounds {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector3d high = Eigen::Vector3d::Constant(std::numeric_limits<double>::lowest());
  void Add(const Eigen::Vector3d& p) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  bool empty() const { return low.x() > high.x(); }
};

// The tracks drawn of a set: evenly spaced indices.
std::vector<int> DrawnPoints(const Tracks& tracks, int max_points) {
  std::vector<int> drawn;
  const int shown = std::min(tracks.num_points, max_points);
  for (int i = 0; i < shown; ++i) drawn.push_back(static_cast<int>(static_cast<int64_t>(i) * tracks.num_points / shown));
  return drawn;
}

// The set's drawn tracks into the blob, quantised over their own extent, which also widens `scene`; `action` widens
// by the robot's and the objects' tracks (where the page's camera looks first).
nlohmann::json AddTracks(const NamedTracks& set, const std::vector<int>& drawn, Blob* blob, Bounds* scene,
                         Bounds* action) {
  const Tracks& t = *set.tracks;
  Bounds bounds;
  for (int f = 0; f < t.num_frames; ++f) {
    for (int n : drawn) {
      bounds.Add(t.point(f, n).cast<double>());
      const auto label = static_cast<PointLabel>(t.label[n]);
      if (label == PointLabel::kRobot || label == PointLabel::kObject) action->Add(t.point(f, n).cast<double>());
    }
  }
  if (!bounds.empty()) {
    scene->Add(bounds.low);
    scene->Add(bounds.high);
  }
  if (bounds.empty()) bounds.Add(Eigen::Vector3d::Zero());
  const Quantiser q(bounds.low, bounds.high);
  std::vector<int16_t> points;
  std::vector<uint8_t> visible, labels;
  points.reserve(3 * static_cast<size_t>(t.num_frames) * drawn.size());
  visible.reserve(static_cast<size_t>(t.num_frames) * drawn.size());
  for (int f = 0; f < t.num_frames; ++f) {
    for (int n : drawn) {
      q.Put(t.point(f, n).cast<double>(), &points);
      visible.push_back(t.is_visible(f, n) ? 1 : 0);
    }
  }
  for (int n : drawn) labels.push_back(t.label[n]);
  nlohmann::json json = q.Json();
  json["name"] = set.name;
  json["num_points"] = drawn.size();
  json["points"] = blob->Add(points);
  json["visible"] = blob->Add(visible);
  json["labels"] = blob->Add(labels);
  return json;
}

// Every k-th valid depth pixel of every camera and frame, lifted to the world with its colour; `slices[t][c]` is
// [first point, count] of camera c at frame t.
nlohmann::json AddCloud(const Episode& episode, const ViewOptions& options, const Bounds& bounds, Blob* blob,
                        int64_t* total, Progress* progress) {
  const Quantiser q(bounds.low, bounds.high);
  std::vector<int16_t> positions;
  std::vector<uint8_t> colours;
  nlohmann::json slices = nlohmann::json::array();
  // A long episode's frames share the page's budget.
  const int64_t per_frame = std::min<int64_t>(options.cloud_points, options.max_cloud_points / episode.num_frames());
  const int per_camera = static_cast<int>(per_frame / std::max(1, episode.num_cameras()));
  // At most this many points: reserved, so that the arrays do not grow by doubling (untouched pages cost nothing).
  const size_t most_points = static_cast<size_t>(per_camera) * episode.num_cameras() * episode.num_frames();
  positions.reserve(3 * most_points);
  colours.reserve(3 * most_points);
  std::vector<RayTable> rays;
  for (const RigCamera& camera : episode.rig.cameras) rays.push_back(RayTable::Compute(camera.intrinsics));
  ProgressStart(progress, "view cloud", episode.num_frames());
  for (int t = 0; t < episode.num_frames(); ++t) {
    nlohmann::json frame = nlohmann::json::array();
    for (int c = 0; c < episode.num_cameras(); ++c) {
      const size_t first = positions.size() / 3;
      if (per_camera > 0) {
        const RigCamera& camera = episode.rig.cameras[c];
        RgbdFrame image;  // depth and colour (not the mask)
        image.depth = LoadFrameDepth(episode, c, t);
        image.color = LoadFrameColor(episode, c, t);
        const int64_t valid = std::count_if(image.depth.data.begin(), image.depth.data.end(), [](uint16_t d) { return d > 0; });
        const int64_t step = std::max<int64_t>(1, (valid + per_camera - 1) / per_camera);
        const Eigen::Isometry3d world_from_camera = camera.WorldFromCamera(episode.frames[t]);
        int64_t until_taken = 0;  // valid pixels to skip before the next one taken: every step-th, from the first
        for (int v = 0; v < image.depth.height; ++v) {
          for (int u = 0; u < image.depth.width; ++u) {
            const uint16_t d = image.depth.at(u, v);
            if (d == 0) continue;
            if (until_taken-- > 0) continue;
            until_taken = step - 1;
            if (std::isnan(rays[c].x(u, v))) continue;
            const double z = d * camera.depth_scale_m;
            const Eigen::Vector3d p = world_from_camera * Eigen::Vector3d(rays[c].x(u, v) * z, rays[c].y(u, v) * z, z);
            if (!q.Contains(p)) continue;  // far background beyond the scene's box
            q.Put(p, &positions);
            const size_t pixel = 3 * (static_cast<size_t>(v) * image.color.width + u);
            colours.insert(colours.end(), image.color.rgb.begin() + pixel, image.color.rgb.begin() + pixel + 3);
          }
        }
      }
      frame.push_back({first, positions.size() / 3 - first});
    }
    slices.push_back(frame);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  *total = static_cast<int64_t>(positions.size() / 3);
  nlohmann::json json = q.Json();
  json["points_per_frame"] = per_frame;
  json["asked_points_per_frame"] = options.cloud_points;
  json["positions"] = blob->Add(positions);
  json["colours"] = blob->Add(colours);
  json["slices"] = slices;
  return json;
}

nlohmann::json AddCameras(const Episode& episode, Blob* blob) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const RigCamera& camera : episode.rig.cameras) {
    std::vector<float> poses;  // row-major 4x4 world_from_camera per frame (one for a fixed camera)
    const int count = camera.is_moving() ? episode.num_frames() : 1;
    for (int t = 0; t < count; ++t) {
      const Eigen::Matrix4d m = camera.WorldFromCamera(episode.frames[t]).matrix();
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) poses.push_back(static_cast<float>(m(r, c)));
      }
    }
    const CameraIntrinsics& k = camera.intrinsics;
    cameras.push_back({{"name", camera.name}, {"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy},
                       {"cx", k.cx}, {"cy", k.cy}, {"moving", camera.is_moving()}, {"poses", blob->Add(poses)}});
  }
  return cameras;
}

// A script's text safe inside <script>…</script>.
std::string Inline(std::string script) {
  for (size_t at = script.find("</script"); at != std::string::npos; at = script.find("</script", at)) {
    script.replace(at, 2, "<\\/");
  }
  return script;
}

constexpr const char* kStyle =
    "body{margin:0;overflow:hidden;background:#15171c;font:12px system-ui,sans-serif;color:#ddd}"
    "#panel{position:absolute;top:8px;left:8px;background:rgba(20,22,28,.88);padding:8px 10px;border-radius:6px;"
    "max-width:460px}#panel div{margin:4px 0}#frame{width:420px}label{margin-right:6px}";

}  // namespace

ViewSummary RunView(const Episode& episode, const std::vector<NamedTracks>& tracks, const ViewOptions& options,
                    const std::string& viewer_script, const std::string& html_path, Progress* progress) {
  options.Check();
  ViewSummary summary;
  Blob blob;
  nlohmann::json meta = {{"title", options.title.empty() ? episode.path : options.title},
                         {"frames", episode.num_frames()}, {"frame_numbers", episode.frames}, {"fps", options.fps}};
  Bounds bounds, action;
  nlohmann::json sets = nlohmann::json::array();
  for (const NamedTracks& set : tracks) {
    if (set.tracks->num_frames != episode.num_frames()) {
      throw InputError(episode.path, "frames", std::to_string(set.tracks->num_frames) + " frames (as " + set.name + ")",
                       std::to_string(episode.num_frames()));
    }
    const std::vector<int> drawn = DrawnPoints(*set.tracks, options.max_points);
    const size_t before = blob.size();
    sets.push_back(AddTracks(set, drawn, &blob, &bounds, &action));
    summary.part_bytes["tracks " + set.name] = static_cast<int64_t>(blob.size() - before);
    summary.tracks_drawn.push_back(static_cast<int>(drawn.size()));
  }
  meta["tracks"] = sets;
  // Where the page's camera looks first: the robot's and the objects' tracks (else all tracks); the whole scene (all
  // tracks) is a click away.
  const auto box = [](const Bounds& b) {
    return nlohmann::json{{"min", {b.low.x(), b.low.y(), b.low.z()}}, {"max", {b.high.x(), b.high.y(), b.high.z()}}};
  };
  if (!bounds.empty()) meta["scene_focus"] = box(bounds);
  if (!action.empty() || !bounds.empty()) meta["focus"] = box(action.empty() ? bounds : action);
  // The scene's extent: the tracks' (the cloud's far background would blur the quantisation), else the cameras'.
  for (const RigCamera& camera : episode.rig.cameras) bounds.Add(camera.WorldFromCamera(episode.frames[0]).translation());
  meta["bounds"] = {{"min", {bounds.low.x(), bounds.low.y(), bounds.low.z()}},
                    {"max", {bounds.high.x(), bounds.high.y(), bounds.high.z()}}};
  size_t before = blob.size();
  meta["cameras"] = AddCameras(episode, &blob);
  summary.part_bytes["cameras"] = static_cast<int64_t>(blob.size() - before);
  before = blob.size();
  Bounds cloud_bounds = bounds;
  cloud_bounds.low -= (bounds.high - bounds.low);  // room for the cloud around the tracks and cameras
  cloud_bounds.high += (bounds.high - bounds.low);
  meta["cloud"] = AddCloud(episode, options, cloud_bounds, &blob, &summary.cloud_points, progress);
  summary.part_bytes["cloud"] = static_cast<int64_t>(blob.size() - before);
  summary.part_bytes["viewer script"] = static_cast<int64_t>(viewer_script.size());
  summary.cloud_points_per_frame = meta["cloud"]["points_per_frame"].get<int>();
  // Streamed to the file: the page is never held in memory, its binary part neither (a temporary file).
  AtomicFile file(html_path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>p4d view</title><style>" << kStyle
        << "</style></head><body><div id=\"panel\"></div>\n<script id=\"p4d-meta\" type=\"application/json\">"
        << Inline(meta.dump()) << "</script>\n<script id=\"p4d-data\" type=\"application/octet-stream\">";
    blob.WriteBase64(&out);
    out << "</script>\n<script>" << Inline(viewer_script) << "</script>\n</body></html>\n";
    out.flush();
    if (!out) throw InputError(html_path, "file", "a writable page", "a failed write (disk full?)");
    summary.bytes = static_cast<int64_t>(out.tellp());
  }
  file.Commit();
  summary.frames = episode.num_frames();
  summary.cameras = episode.num_cameras();
  return summary;
}

}  // namespace p4d
