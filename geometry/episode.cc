#include "geometry/episode.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text_lines.h"
#include "geometry/frame_cache.h"
#include "geometry/rigid.h"

namespace p4d {
namespace fs = std::filesystem;
namespace {

bool IsImageExtension(std::string extension) {
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  return extension == ".png" || extension == ".jpg" || extension == ".jpeg";
}

// Frame numbers have at most this many digits (they must fit an int64).
constexpr size_t kMaxFrameDigits = 18;

// Frame number -> path of the images in `folder`, whose stems must be frame numbers ("000042.png").
std::map<int64_t, std::string> ListFrames(const fs::path& folder, bool required) {
  std::map<int64_t, std::string> frames;
  if (!fs::is_directory(folder)) {
    if (required) throw InputError(folder.string(), "folder", "an image folder", "no such folder");
    return frames;
  }
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || !IsImageExtension(entry.path().extension().string())) continue;
    const std::string stem = entry.path().stem().string();
    if (stem.empty() || !std::all_of(stem.begin(), stem.end(), [](unsigned char c) { return std::isdigit(c); })) {
      throw InputError(entry.path().string(), "file name", "a frame number such as 000042.png", "'" + stem + "'");
    }
    if (stem.size() > kMaxFrameDigits) {
      throw InputError(entry.path().string(), "file name",
                       "a frame number of at most " + std::to_string(kMaxFrameDigits) + " digits", "'" + stem + "'");
    }
    const int64_t frame = std::stoll(stem);
    auto [it, inserted] = frames.emplace(frame, entry.path().string());
    if (!inserted) {
      throw InputError(entry.path().string(), "file name", "one image per frame number",
                       "frame " + std::to_string(frame) + " also in '" + it->second + "'");
    }
  }
  return frames;
}

void RequireSameFrames(const std::map<int64_t, std::string>& reference, const std::string& reference_name,
                       const std::map<int64_t, std::string>& other, const fs::path& other_folder) {
  for (const auto& [frame, path] : reference) {
    if (!other.count(frame)) {
      throw InputError(other_folder.string(), "frame " + std::to_string(frame),
                       "an image for every frame of " + reference_name, "none");
    }
  }
  for (const auto& [frame, path] : other) {
    if (!reference.count(frame)) {
      throw InputError(reference_name, "frame " + std::to_string(frame),
                       "an image for every frame of " + other_folder.string(), "none");
    }
  }
}

// Seconds as the shortest text that reads back the same ("5", "0.0667").
std::string Seconds(double seconds) {
  std::ostringstream text;
  text << seconds;
  return text.str();
}

std::vector<double> ReadTimestamps(const fs::path& path, const std::vector<int64_t>& frames) {
  std::map<int64_t, double> by_frame;
  ForEachDataLine(path.string(), [&](int line_number, const std::string& line) {
    std::istringstream fields(line);
    int64_t frame;
    double seconds;
    if (!(fields >> frame >> seconds) || !std::isfinite(seconds)) {
      throw InputError(path.string(), "line " + std::to_string(line_number), "'frame seconds'", "'" + line + "'");
    }
    by_frame[frame] = seconds;
  });
  std::vector<double> timestamps;
  for (int64_t frame : frames) {
    auto it = by_frame.find(frame);
    if (it == by_frame.end()) {
      throw InputError(path.string(), "frame " + std::to_string(frame), "a timestamp for every frame", "none");
    }
    if (!timestamps.empty() && !(it->second > timestamps.back())) {
      throw InputError(path.string(), "frame " + std::to_string(frame),
                       "a time after the previous frame's (" + Seconds(timestamps.back()) + " s)",
                       Seconds(it->second) + " s");
    }
    timestamps.push_back(it->second);
  }
  return timestamps;
}

Episode OpenP4dEpisode(const fs::path& root) {
  Episode episode;
  episode.path = root.string();
  episode.layout = EpisodeLayout::kP4d;
  const fs::path rig_path = root / "rig.yaml";
  if (!fs::exists(rig_path)) throw InputError(rig_path.string(), "rig file", "an existing rig.yaml", "no such file");
  episode.rig = ReadRig(rig_path.string());

  std::map<int64_t, std::string> reference;
  std::string reference_name;
  std::vector<std::array<std::map<int64_t, std::string>, 3>> listed;
  for (const RigCamera& camera : episode.rig.cameras) {
    const fs::path folder = root / camera.name;
    std::array<std::map<int64_t, std::string>, 3> lists = {ListFrames(folder / "rgb", true),
                                                            ListFrames(folder / "depth", true),
                                                            ListFrames(folder / "mask", false)};
    if (reference_name.empty()) {
      reference = lists[0];
      reference_name = (folder / "rgb").string();
    } else {
      RequireSameFrames(reference, reference_name, lists[0], folder / "rgb");
    }
    RequireSameFrames(lists[0], (folder / "rgb").string(), lists[1], folder / "depth");
    if (!lists[2].empty()) RequireSameFrames(lists[0], (folder / "rgb").string(), lists[2], folder / "mask");
    listed.push_back(std::move(lists));
  }
  if (reference.empty()) {
    throw InputError(root.string(), "frames", "at least one RGB-D frame", "an empty episode (no images in " +
                     reference_name + ")");
  }
  for (const auto& [frame, path] : reference) episode.frames.push_back(frame);
  for (size_t c = 0; c < listed.size(); ++c) {
    const RigCamera& camera = episode.rig.cameras[c];
    std::vector<FrameFiles> files;
    for (int64_t frame : episode.frames) {
      if (camera.is_moving()) camera.WorldFromCamera(frame);  // throws for a missing pose
      const auto mask = listed[c][2].find(frame);
      files.push_back({listed[c][0].at(frame), listed[c][1].at(frame),
                       mask == listed[c][2].end() ? std::string() : mask->second});
    }
    episode.files.push_back(std::move(files));
  }
  if (fs::exists(root / "timestamps.txt")) episode.timestamps_s = ReadTimestamps(root / "timestamps.txt", episode.frames);
  if (fs::exists(root / "masks.yaml")) episode.masks_yaml = (root / "masks.yaml").string();
  episode.intrinsics_source = "rig.yaml";
  return episode;
}

struct Stamped {
  double seconds;
  std::vector<std::string> fields;
  int line_number = 0;
};

// Reads a TUM list: "timestamp field..." per line, '#' comments. Sorted by time.
std::vector<Stamped> ReadTumList(const fs::path& path, size_t field_count) {
  std::vector<Stamped> rows;
  ForEachDataLine(path.string(), [&](int line_number, const std::string& line) {
    std::istringstream fields(line);
    Stamped row;
    row.line_number = line_number;
    std::string field;
    if (!(fields >> row.seconds)) {
      throw InputError(path.string(), "line " + std::to_string(line_number), "'timestamp ...'", "'" + line + "'");
    }
    while (fields >> field) row.fields.push_back(field);
    if (row.fields.size() != field_count) {
      throw InputError(path.string(), "line " + std::to_string(line_number),
                       "a timestamp and " + std::to_string(field_count) + " fields", "'" + line + "'");
    }
    rows.push_back(std::move(row));
  });
  std::stable_sort(rows.begin(), rows.end(), [](const Stamped& a, const Stamped& b) { return a.seconds < b.seconds; });
  // Two rows at one time would make the association (and the interpolated pose) depend on the file's order.
  for (size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].seconds == rows[i - 1].seconds) {
      const int line = std::max(rows[i].line_number, rows[i - 1].line_number);
      throw InputError(path.string(), "line " + std::to_string(line),
                       field_count == 7 ? "one pose per timestamp" : "one entry per timestamp",
                       Seconds(rows[i].seconds) + " twice");
    }
  }
  return rows;
}

// Index of the row nearest in time to `seconds`, or -1 when none is within `tolerance`.
int Nearest(const std::vector<Stamped>& rows, double seconds, double tolerance) {
  auto it = std::lower_bound(rows.begin(), rows.end(), seconds,
                             [](const Stamped& row, double t) { return row.seconds < t; });
  int best = -1;
  double best_difference = tolerance;
  for (auto candidate : {it, it == rows.begin() ? it : it - 1}) {
    if (candidate == rows.end()) continue;
    const double difference = std::abs(candidate->seconds - seconds);
    if (difference <= best_difference) {
      best_difference = difference;
      best = static_cast<int>(candidate - rows.begin());
    }
  }
  return best;
}

// A TUM sequence's published colour calibration (vision.in.tum.de, "File formats"; freiburg3 images are already
// undistorted).
struct TumCalibration {
  int freiburg;
  CameraIntrinsics intrinsics;
};
const TumCalibration kTumCalibrations[] = {
    {1, {640, 480, 517.306408, 516.469215, 318.643040, 255.313989, DistortionModel::kOpenCv,
         {0.262383, -0.953104, -0.005358, 0.002628, 1.163314}}},
    {2, {640, 480, 520.908620, 521.007327, 325.141442, 249.701764, DistortionModel::kOpenCv,
         {0.231222, -0.784899, -0.003257, -0.000105, 0.917205}}},
    {3, {640, 480, 535.4, 539.2, 320.1, 247.6, DistortionModel::kNone, {0, 0, 0, 0, 0}}},
};
// TUM's recommendation for its pre-registered depth when the sequence is unknown: the ROS defaults.
const CameraIntrinsics kRosDefaultIntrinsics = {640, 480, 525.0, 525.0, 319.5, 239.5, DistortionModel::kNone,
                                                {0, 0, 0, 0, 0}};

// The freiburg number a text names ("freiburg3", "fr3"), or 0.
int FreiburgIn(const std::string& text) {
  static const std::regex pattern("(freiburg|fr)([123])(\\b|_)");
  std::smatch match;
  return std::regex_search(text, match, pattern) ? match[2].str()[0] - '0' : 0;
}

// The intrinsics of a TUM folder: its intrinsics.yaml, else the published calibration of the sequence that
// rgb.txt's header ("# file: 'rgbd_dataset_freiburg3_teddy.bag'") or the folder's name identifies, else the ROS
// defaults. `source` says which.
CameraIntrinsics TumIntrinsics(const fs::path& root, std::string* source) {
  if (fs::exists(root / "intrinsics.yaml")) {
    *source = "intrinsics.yaml";
    return ReadIntrinsicsFile((root / "intrinsics.yaml").string());
  }
  int freiburg = 0;
  std::ifstream rgb(root / "rgb.txt");
  for (std::string line; freiburg == 0 && std::getline(rgb, line) && !line.empty() && line[0] == '#';) {
    freiburg = FreiburgIn(line);
  }
  if (freiburg == 0) freiburg = FreiburgIn(fs::absolute(root).lexically_normal().filename().string());
  for (const TumCalibration& calibration : kTumCalibrations) {
    if (calibration.freiburg == freiburg) {
      *source = "TUM freiburg" + std::to_string(freiburg) + " (published calibration)";
      return calibration.intrinsics;
    }
  }
  *source = "ROS defaults (sequence not identified)";
  return kRosDefaultIntrinsics;
}

// A ground-truth row as a pose; InputError naming the file for a malformed field.
// Quaternions shorter than this are no rotation (a zero quaternion would normalise to NaN).
constexpr double kMinQuaternionNorm = 1e-6;

Eigen::Isometry3d TumPose(const fs::path& path, const Stamped& row) {
  double values[7];
  for (int i = 0; i < 7; ++i) {
    try {
      values[i] = std::stod(row.fields[i]);
    } catch (const std::exception&) {
      throw InputError(path.string(), "pose at " + std::to_string(row.seconds),
                       "'timestamp tx ty tz qx qy qz qw' numbers", "'" + row.fields[i] + "'");
    }
  }
  const Eigen::Quaterniond rotation(values[6], values[3], values[4], values[5]);
  bool finite = true;
  for (double v : values) finite = finite && std::isfinite(v);
  if (!finite || !(rotation.norm() > kMinQuaternionNorm)) {
    throw InputError(path.string(), "pose at " + std::to_string(row.seconds),
                     "finite values and a non-zero quaternion", finite ? "a zero quaternion" : "NaN or infinity");
  }
  return IsometryFromTranslationQuaternion({values[0], values[1], values[2]}, rotation);
}

// The camera pose at `seconds`: interpolated between the ground-truth poses around it (translation linearly,
// rotation by slerp) when they are at most max_pose_gap_s apart, else the nearest within max_time_difference_s.
// False when neither exists.
bool TumPoseAt(const fs::path& path, const std::vector<Stamped>& poses, double seconds, const EpisodeOptions& options,
               Eigen::Isometry3d* pose) {
  const auto after = std::lower_bound(poses.begin(), poses.end(), seconds,
                                      [](const Stamped& row, double t) { return row.seconds < t; });
  if (after != poses.end() && after != poses.begin() &&
      after->seconds - (after - 1)->seconds <= options.tum_max_pose_gap_s) {
    const Stamped& before = *(after - 1);
    const double span = after->seconds - before.seconds;
    const double w = span > 0 ? (seconds - before.seconds) / span : 0;
    const Eigen::Isometry3d a = TumPose(path, before), b = TumPose(path, *after);
    const Eigen::Quaterniond q = Eigen::Quaterniond(a.linear()).slerp(w, Eigen::Quaterniond(b.linear()));
    *pose = IsometryFromTranslationQuaternion((1 - w) * a.translation() + w * b.translation(), q);
    return true;
  }
  const int nearest = Nearest(poses, seconds, options.tum_max_time_difference_s);
  if (nearest < 0) return false;
  *pose = TumPose(path, poses[nearest]);
  return true;
}

Episode OpenTumEpisode(const fs::path& root, const EpisodeOptions& options) {
  Episode episode;
  episode.path = root.string();
  episode.layout = EpisodeLayout::kTum;
  const fs::path groundtruth_path = root / "groundtruth.txt";
  if (!fs::exists(groundtruth_path)) {
    throw InputError(groundtruth_path.string(), "file", "TUM ground-truth poses (camera poses are needed to lift to "
                     "the world frame)", "no such file");
  }
  const std::vector<Stamped> rgb = ReadTumList(root / "rgb.txt", 1);
  const std::vector<Stamped> depth = ReadTumList(root / "depth.txt", 1);
  const std::vector<Stamped> poses = ReadTumList(groundtruth_path, 7);

  RigCamera camera;
  camera.name = "rgb";
  camera.intrinsics = TumIntrinsics(root, &episode.intrinsics_source);
  camera.depth_scale_m = 1.0 / 5000.0;
  camera.poses_file = "groundtruth.txt";

  std::vector<FrameFiles> files;
  for (const Stamped& row : rgb) {
    const int d = Nearest(depth, row.seconds, options.tum_max_time_difference_s);
    Eigen::Isometry3d pose;
    if (d < 0 || !TumPoseAt(groundtruth_path, poses, row.seconds, options, &pose)) {
      ++episode.unassociated_frames;
      continue;
    }
    const FrameFiles frame_files{(root / row.fields[0]).string(), (root / depth[d].fields[0]).string(), ""};
    if (!fs::exists(frame_files.rgb) || !fs::exists(frame_files.depth)) {
      ++episode.missing_files;
      continue;
    }
    const int64_t frame = static_cast<int64_t>(episode.frames.size());
    camera.world_from_camera_per_frame[frame] = pose;
    episode.frames.push_back(frame);
    episode.timestamps_s.push_back(row.seconds);
    files.push_back(frame_files);
  }
  if (episode.num_frames() < options.tum_min_frames) {
    throw InputError((root / "rgb.txt").string(), "frames",
                     "at least " + std::to_string(options.tum_min_frames) +
                         " RGB frame(s) with their files, depth and a pose within " +
                         std::to_string(options.tum_max_time_difference_s) + " s",
                     std::to_string(episode.num_frames()) + " of " + std::to_string(rgb.size()) + " (" +
                         std::to_string(episode.missing_files) + " with missing files, " +
                         std::to_string(episode.unassociated_frames) + " without depth or pose)");
  }
  episode.rig.cameras.push_back(std::move(camera));
  episode.files.push_back(std::move(files));
  return episode;
}

void RequireSize(const std::string& path, const char* what, int width, int height, const RigCamera& camera) {
  if (width != camera.intrinsics.width || height != camera.intrinsics.height) {
    throw InputError(path, what,
                     std::to_string(camera.intrinsics.width) + "x" + std::to_string(camera.intrinsics.height) +
                         " (camera '" + camera.name + "' in the rig)",
                     std::to_string(width) + "x" + std::to_string(height));
  }
}

}  // namespace

void EpisodeOptions::Check() const { CheckFields(*this, "EpisodeOptions"); }

bool Episode::has_masks(int camera) const {
  return !files[camera].empty() && !files[camera].front().mask.empty();
}

const char* LayoutName(EpisodeLayout layout) {
  switch (layout) {
    case EpisodeLayout::kP4d:
      return "p4d";
    case EpisodeLayout::kTum:
      return "tum";
    case EpisodeLayout::kRobomimic:
      return "robomimic";
    case EpisodeLayout::kRosbag:
      return "rosbag";
    case EpisodeLayout::kRosbag2:
      return "rosbag2";
  }
  P4D_CHECK(false, "an EpisodeLayout without a name");
  return "";
}

bool IsHdf5FileName(const std::string& path) {
  const std::string extension = fs::path(path).extension().string();
  return extension == ".hdf5" || extension == ".h5";
}

std::optional<DemoPath> ParseDemoPath(const std::string& episode) {
  const size_t hash = episode.rfind('#');
  if (hash == std::string::npos || !IsHdf5FileName(episode.substr(0, hash))) return std::nullopt;
  return DemoPath{episode.substr(0, hash), episode.substr(hash + 1)};
}

namespace {

bool IsTumFolder(const std::string& path) {
  const fs::path root(path);
  return fs::is_directory(root) && fs::exists(root / "rgb.txt") && fs::exists(root / "depth.txt") &&
         !fs::exists(root / "rig.yaml");
}
bool IsFolder(const std::string& path) { return fs::is_directory(path); }
Episode OpenTumFolder(const std::string& path, const EpisodeOptions& options) { return OpenTumEpisode(path, options); }
Episode OpenP4dFolder(const std::string& path, const EpisodeOptions& /*options*/) { return OpenP4dEpisode(path); }

}  // namespace

EpisodeFormats::EpisodeFormats()
    : built_in_{{"tum", &IsTumFolder, &OpenTumFolder}, {"p4d", &IsFolder, &OpenP4dFolder}} {}

void EpisodeFormats::Add(const EpisodeFormat& format) {
  P4D_CHECK(format.claims != nullptr && format.open != nullptr, "episode format '" + format.name + "' is incomplete");
  for (EpisodeFormat& f : added_) {
    if (f.name == format.name) {
      f = format;
      return;
    }
  }
  added_.push_back(format);
}

std::vector<std::string> EpisodeFormats::Names() const {
  std::vector<std::string> names;
  for (const std::vector<EpisodeFormat>* formats : {&added_, &built_in_}) {
    for (const EpisodeFormat& f : *formats) names.push_back(f.name);
  }
  return names;
}

Episode EpisodeFormats::Open(const std::string& path, const EpisodeOptions& options) const {
  for (const std::vector<EpisodeFormat>* formats : {&added_, &built_in_}) {
    for (const EpisodeFormat& f : *formats) {
      if (f.claims(path)) return f.open(path, options);
    }
  }
  throw InputError(path, "episode", "an episode folder", "no such folder");
}

EpisodeFormats& RegisteredEpisodeFormats() {
  static EpisodeFormats formats;
  return formats;
}

void RegisterEpisodeFormat(const EpisodeFormat& format) { RegisteredEpisodeFormats().Add(format); }

Episode OpenEpisode(const std::string& path, const EpisodeOptions& options) {
  options.Check();
  return RegisteredEpisodeFormats().Open(path, options);
}

namespace {

// `decode()`, through the episode's frame cache when it has one: looked up by `path` (a FrameSource's images, with
// no path, by camera and frame) and stored after decoding.
template <typename Image, typename Decode>
Image Cached(const Episode& episode, FrameCache::Kind kind, const std::string& path, int camera, int frame_index,
             Decode decode) {
  FrameCache* cache = episode.frame_cache.get();
  if (!cache) return decode();
  const FrameCache::Key key =
      path.empty() ? FrameCache::SourceKey(kind, camera, frame_index) : FrameCache::FileKey(kind, path);
  return cache->GetOrDecode<Image>(key, camera, decode);
}

// The decoders behind the loaders (a frame's depth, colour and mask, checked against the rig camera's size).
DepthImage DecodeDepth(const Episode& episode, int camera, int frame_index) {
  if (episode.frame_source) return episode.frame_source->Load(episode, camera, frame_index, false, true).depth;
  const std::string& path = episode.files[camera][frame_index].depth;
  DepthImage depth = LoadDepthImage(path);
  RequireSize(path, "depth image size", depth.width, depth.height, episode.rig.cameras[camera]);
  return depth;
}

ColorImage DecodeColor(const Episode& episode, int camera, int frame_index) {
  if (episode.frame_source) return episode.frame_source->Load(episode, camera, frame_index, true, false).color;
  const std::string& path = episode.files[camera][frame_index].rgb;
  ColorImage color = LoadColorImage(path);
  RequireSize(path, "colour image size", color.width, color.height, episode.rig.cameras[camera]);
  return color;
}

LabelImage DecodeMask(const Episode& episode, int camera, int frame_index) {
  const std::string& path = episode.files[camera][frame_index].mask;
  LabelImage mask = LoadLabelImage(path);
  RequireSize(path, "mask image size", mask.width, mask.height, episode.rig.cameras[camera]);
  return mask;
}

}  // namespace

RgbdFrame LoadFrame(const Episode& episode, int camera, int frame_index) {
  RgbdFrame frame;
  frame.depth = LoadFrameDepth(episode, camera, frame_index);
  frame.color = LoadFrameColor(episode, camera, frame_index);
  const FrameFiles& files = episode.files[camera][frame_index];
  if (!files.mask.empty()) {
    frame.mask = Cached<LabelImage>(episode, FrameCache::Kind::kLabel, files.mask, camera, frame_index,
                                    [&] { return DecodeMask(episode, camera, frame_index); });
  }
  return frame;
}

DepthImage LoadFrameDepth(const Episode& episode, int camera, int frame_index) {
  P4D_CHECK(camera >= 0 && camera < episode.num_cameras(), "camera index out of range");
  P4D_CHECK(frame_index >= 0 && frame_index < episode.num_frames(), "frame index out of range");
  const std::string path = episode.frame_source ? "" : episode.files[camera][frame_index].depth;
  return Cached<DepthImage>(episode, FrameCache::Kind::kDepth, path, camera, frame_index,
                            [&] { return DecodeDepth(episode, camera, frame_index); });
}

ColorImage LoadFrameColor(const Episode& episode, int camera, int frame_index) {
  P4D_CHECK(camera >= 0 && camera < episode.num_cameras(), "camera index out of range");
  P4D_CHECK(frame_index >= 0 && frame_index < episode.num_frames(), "frame index out of range");
  const std::string path = episode.frame_source ? "" : episode.files[camera][frame_index].rgb;
  return Cached<ColorImage>(episode, FrameCache::Kind::kColor, path, camera, frame_index,
                            [&] { return DecodeColor(episode, camera, frame_index); });
}

bool PrefetchFrame(const Episode& episode, const FrameRead& read) {
  FrameCache* cache = episode.frame_cache.get();
  if (cache == nullptr || episode.frame_source) return false;
  const int c = read.camera, t = read.frame_index;
  P4D_CHECK(c >= 0 && c < episode.num_cameras() && t >= 0 && t < episode.num_frames(), "frame out of range");
  const FrameFiles& files = episode.files[c][t];
  using Kind = FrameCache::Kind;
  if (read.depth && !cache->Prefetch<DepthImage>(FrameCache::FileKey(Kind::kDepth, files.depth), c,
                                                 [&] { return DecodeDepth(episode, c, t); })) {
    return false;
  }
  if (read.color && !cache->Prefetch<ColorImage>(FrameCache::FileKey(Kind::kColor, files.rgb), c,
                                                 [&] { return DecodeColor(episode, c, t); })) {
    return false;
  }
  return !read.mask || files.mask.empty() ||
         cache->Prefetch<LabelImage>(FrameCache::FileKey(Kind::kLabel, files.mask), c,
                                     [&] { return DecodeMask(episode, c, t); });
}

GreyImage LoadFrameGrey(const Episode& episode, int camera, int frame_index) {
  if (!episode.frame_source) {
    const std::string& path = episode.files[camera][frame_index].rgb;
    return Cached<GreyImage>(episode, FrameCache::Kind::kGrey, path, camera, frame_index,
                             [&] { return LoadGreyImage(path); });
  }
  ColorImage color = LoadFrameColor(episode, camera, frame_index);
  GreyImage grey;
  grey.width = color.width;
  grey.height = color.height;
  grey.data.resize(static_cast<size_t>(color.width) * color.height);
  const cv::Mat rgb(color.height, color.width, CV_8UC3, color.rgb.data());
  cv::Mat out(grey.height, grey.width, CV_8UC1, grey.data.data());
  cv::cvtColor(rgb, out, cv::COLOR_RGB2GRAY);
  return grey;
}

std::string FrameDepthName(const Episode& episode, int camera, int frame_index) {
  if (!episode.frame_source) return episode.files[camera][frame_index].depth;
  return episode.frame_source->DepthName(camera, frame_index);
}

}  // namespace p4d
