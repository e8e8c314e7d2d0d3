// p4d calibrate INPUT --target TARGET -o rig.yaml: detection, Ceres rig calibration, rig file and report.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "calib/calibrate.h"
#include "calib/detect.h"
#include "calib/detect_episode.h"
#include "calib/report.h"
#include "calib/video_sync.h"
#include "core/error.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct CalibrateArgs {
  std::string input;
  std::vector<std::string> camera_dirs;  // NAME=DIR or NAME=VIDEO
  std::vector<std::string> timestamps;   // caliscope timestamps CSV of the videos, or NAME=FILE per camera
  std::string target;
  std::string output;
  std::string report;
  std::string given_rig;
  double world_tag_size_m = 0;
  double report_magnification = 0;  // 0 = auto: the RMS residual drawn 10 px long
  int report_views = 4;             // views drawn per camera (the worst first)
  EpisodeDetectionOptions detection;
  CalibrationOptions options;
  VideoSyncOptions video;
};

// --world-tag-size-m must be below this, metres: a larger tag is a size given in millimetres by mistake.
constexpr double kMaxWorldTagSizeM = 1;
// --report-magnification 0 (auto): residual vectors are magnified so that the RMS error is drawn this long,
// pixels, with the RMS taken as at least kMinAutoMagnificationRmsPx and the magnification at least 1.
constexpr double kAutoResidualLengthPx = 10.0;
constexpr double kMinAutoMagnificationRmsPx = 1e-3;
constexpr double kMinAutoMagnification = 1.0;

struct CameraSource {
  std::string name;
  fs::path folder;     // a folder of images, or a video file
  bool video = false;  // `folder` is a video file
};

// The cameras and their image folders: --camera NAME=FOLDER, else the cameras of INPUT's rig.yaml (read into
// *input_rig), else INPUT's sub-folders (their rgb/ when present).
std::vector<CameraSource> CameraSources(const CalibrateArgs& args, std::optional<Rig>* input_rig) {
  std::vector<CameraSource> sources;
  if (!args.camera_dirs.empty()) {
    for (const std::string& spec : args.camera_dirs) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
        throw InputError("--camera", "value", "NAME=FOLDER", "'" + spec + "'");
      }
      const fs::path path = spec.substr(eq + 1);
      std::error_code error;
      sources.push_back({spec.substr(0, eq), path, fs::is_regular_file(path, error)});
    }
  }
  if (!args.input.empty()) {
    const fs::path input(args.input);
    if (!fs::is_directory(input)) throw InputError(args.input, "input", "an episode or a folder of camera folders", "no such folder");
    if (fs::exists(input / "rig.yaml")) *input_rig = ReadRig((input / "rig.yaml").string());
    if (sources.empty()) {
      if (*input_rig) {
        for (const RigCamera& camera : (*input_rig)->cameras) sources.push_back({camera.name, input / camera.name / "rgb"});
      } else {
        std::vector<fs::path> folders;
        for (const fs::directory_entry& entry : fs::directory_iterator(input)) {
          if (entry.is_directory()) folders.push_back(entry.path());
        }
        std::sort(folders.begin(), folders.end());
        for (const fs::path& folder : folders) {
          sources.push_back({folder.filename().string(), fs::is_directory(folder / "rgb") ? folder / "rgb" : folder});
        }
      }
    }
  }
  if (sources.empty()) {
    throw InputError("calibrate: expected INPUT (an episode or a folder of camera folders) or --camera NAME=FOLDER");
  }
  return sources;
}

// The calibration options with --world's needs met: "tag" checks its flags (RunCalibration works in the world
// camera's frame, the tag's frame is applied afterwards); "given" reads the world camera's pose from --given-rig.
CalibrationOptions WorldOptions(const CalibrateArgs& args, const CalibrationTarget& target,
                                const std::vector<CameraSource>& sources) {
  CalibrationOptions options = args.options;
  const int world_tag_id = args.detection.world_tag_id;
  if (options.world == WorldFrame::kTag) {
    if (world_tag_id < 0 || !(args.world_tag_size_m > 0 && args.world_tag_size_m < kMaxWorldTagSizeM)) {
      throw InputError("calibrate: --world tag needs --world-tag-id N and --world-tag-size-m (metres, < 1)");
    }
    if (target.type != CalibrationTarget::Type::kAprilTagGrid) {
      throw InputError("calibrate: --world tag needs an AprilTag target (the world tag is found by the same detector)");
    }
    if (world_tag_id >= target.first_id && world_tag_id < target.first_id + target.num_tags()) {
      throw InputError("calibrate: --world-tag-id " + std::to_string(world_tag_id) +
                       " is a tag of the moving target; the world tag must have another id");
    }
  }
  if (options.world == WorldFrame::kGiven) {
    if (args.given_rig.empty()) throw InputError("calibrate: --world given needs --given-rig RIG naming the pose");
    const Rig given = ReadRig(args.given_rig);
    const std::string name = options.world_camera.empty() ? sources[0].name : options.world_camera;
    const RigCamera* camera = given.Find(name);
    if (camera == nullptr || camera->is_moving()) {
      throw InputError(args.given_rig, "cameras", "a camera '" + name + "' with a static world_from_camera",
                       camera == nullptr ? "none" : "a moving camera");
    }
    options.world_camera = name;
    options.world_from_camera_given = *camera->static_world_from_camera;
  }
  return options;
}

// What detection found beyond the calibration input, for the report and --world tag.
struct Detections {
  nlohmann::json json = nlohmann::json::array();  // per camera: the detection counts
  std::map<std::string, GreyImage> backgrounds;   // per camera: the image with the most target points
  std::map<std::string, std::map<int64_t, std::string>> images;  // per camera: its image per frame number
  std::vector<std::vector<std::array<Eigen::Vector2d, 4>>> world_tag_corners;  // per camera
};

nlohmann::json DetectionJson(const std::string& camera, const CameraDetectionCounts& n) {
  return {{"camera", camera}, {"images", n.images}, {"images_with_target", n.images_with_target},
          {"tags_accepted", n.tags_accepted}, {"tags_refined", n.tags_refined},
          {"tags_rejected_hamming", n.tags_rejected_hamming}, {"tags_rejected_margin", n.tags_rejected_margin},
          {"tags_rejected_border", n.tags_rejected_border}, {"tags_rejected_duplicate", n.tags_rejected_duplicate},
          {"tags_other_ids", n.tags_other_ids}, {"views_still", n.views_still}};
}

// Per camera (in `sources`' order) the times of its video's frames from caliscope's one timestamps file.
std::vector<std::vector<double>> CaliscopeFrameTimes(const std::string& path, const std::vector<CameraSource>& sources) {
  const std::map<int, std::vector<double>> times = ReadCaliscopeTimestamps(path);
  std::vector<std::vector<double>> frame_times;
  std::map<int, std::string> named;
  for (const CameraSource& source : sources) {
    const int cam_id = CaliscopeCameraId(source.name, source.folder.string());
    const auto found = times.find(cam_id);
    if (found == times.end()) {
      throw InputError(path, "cam_id", "rows of camera '" + source.name + "' (cam_id " + std::to_string(cam_id) +
                       ": the trailing digits of its video's or its name)", "none");
    }
    named[cam_id] = source.name;
    frame_times.push_back(found->second);
  }
  for (const auto& [cam_id, camera_times] : times) {
    if (!named.count(cam_id)) {
      throw InputError(path, "cam_id", "cameras given with --camera", "rows of cam_id " + std::to_string(cam_id) +
                       ", which no camera's video or name ends in");
    }
  }
  return frame_times;
}

// Per camera (in `sources`' order) the times of its video's frames from its own `frame,time_s` file, given as
// --timestamps NAME=FILE (one per camera).
std::vector<std::vector<double>> PerCameraFrameTimes(const std::vector<std::string>& entries,
                                                     const std::vector<CameraSource>& sources) {
  std::map<std::string, std::string> files;
  for (const std::string& entry : entries) {
    const size_t equals = entry.find('=');
    if (equals == std::string::npos) {
      throw InputError("calibrate: --timestamps " + entry + ": expected NAME=FILE like the other --timestamps (one "
                       "file per camera), or a single caliscope CSV");
    }
    const std::string name = entry.substr(0, equals);
    if (files.count(name)) throw InputError("calibrate: --timestamps names camera '" + name + "' twice");
    files[name] = entry.substr(equals + 1);
  }
  std::vector<std::vector<double>> frame_times;
  for (const CameraSource& source : sources) {
    const auto found = files.find(source.name);
    if (found == files.end()) {
      throw InputError("calibrate: --timestamps: expected NAME=FILE for every video camera, found none for '" +
                       source.name + "'");
    }
    frame_times.push_back(ReadFrameTimes(found->second));
    files.erase(found);
  }
  if (!files.empty()) {
    throw InputError("calibrate: --timestamps " + files.begin()->first + "=" + files.begin()->second +
                     ": expected a camera given with --camera, found no camera '" + files.begin()->first + "'");
  }
  return frame_times;
}

// Per video camera (by index into `sources`), the frame number of each of its frames from --timestamps, frames
// paired by time across the cameras, every --frame-step-th pair kept; none without --timestamps (frame i of a video
// is then frame number i, as the frame numbers of image files). InputError for --timestamps with image folders, a
// camera without rows (or file), or rows (or a file) of a camera not given.
std::map<size_t, std::vector<int64_t>> VideoFrameNumbers(const CalibrateArgs& args,
                                                         const std::vector<CameraSource>& sources) {
  std::map<size_t, std::vector<int64_t>> numbers;
  if (args.timestamps.empty()) return numbers;
  for (const CameraSource& source : sources) {
    if (!source.video) {
      throw InputError("calibrate: --timestamps pairs video frames; camera '" + source.name + "' is a folder of "
                       "images (give every camera as NAME=VIDEO)");
    }
  }
  // One caliscope CSV for all cameras, or NAME=FILE per camera (a single entry naming a camera is the latter).
  const std::string& first = args.timestamps[0];
  const size_t equals = first.find('=');
  bool per_camera = args.timestamps.size() > 1;
  for (const CameraSource& source : sources) per_camera = per_camera || first.substr(0, equals) == source.name;
  const std::vector<std::vector<double>> frame_times =
      per_camera ? PerCameraFrameTimes(args.timestamps, sources) : CaliscopeFrameTimes(first, sources);
  const std::vector<std::vector<int64_t>> paired = PairFramesByTime(frame_times, args.video);
  for (size_t c = 0; c < sources.size(); ++c) numbers[c] = paired[c];
  return numbers;
}

// The target in every camera's images (into input->cameras), with the known intrinsics of INPUT's rig.yaml for
// --fix-intrinsics.
Detections DetectCameras(const CalibrateArgs& args, const CalibrationOptions& options,
                         const std::vector<CameraSource>& sources, const std::optional<Rig>& input_rig,
                         Progress* progress, CalibrationInput* input) {
  Detections detections;
  EpisodeDetector detector(input->target, args.detection);
  const std::map<size_t, std::vector<int64_t>> video_frames = VideoFrameNumbers(args, sources);
  for (size_t c = 0; c < sources.size(); ++c) {
    const CameraSource& source = sources[c];
    const std::map<int64_t, std::string> images =
        source.video ? std::map<int64_t, std::string>() : ListFrameImages(source.folder.string());
    std::optional<CameraIntrinsics> known_intrinsics;
    if (options.fix_intrinsics) {
      const RigCamera* known = input_rig ? input_rig->Find(source.name) : nullptr;
      if (known == nullptr) {
        throw InputError(args.input + "/rig.yaml", "cameras", "intrinsics of camera '" + source.name +
                         "' (--fix-intrinsics)", "none");
      }
      known_intrinsics = known->intrinsics;
    }
    CameraDetections found =
        !source.video ? detector.Detect(source.name, images, progress)
        : video_frames.count(c)
            ? detector.DetectVideo(source.name, source.folder.string(), video_frames.at(c), progress)
            : detector.DetectVideoEvery(source.name, source.folder.string(), args.video.frame_step, progress);
    found.camera.known_intrinsics = known_intrinsics;
    detections.json.push_back(DetectionJson(source.name, found.counts));
    if (found.best_image) detections.backgrounds[source.name] = std::move(*found.best_image);
    detections.images[source.name] = images;
    input->cameras.push_back(std::move(found.camera));
    detections.world_tag_corners.push_back(std::move(found.world_tag_corners));
  }
  return detections;
}

// The calibrated rig, keeping what the input rig knew beyond calibration (depth scales).
Rig WithInputDepthScales(const Rig& calibrated, const std::optional<Rig>& input_rig) {
  Rig rig = calibrated;
  for (RigCamera& camera : rig.cameras) {
    const RigCamera* known = input_rig ? input_rig->Find(camera.name) : nullptr;
    if (known != nullptr) camera.depth_scale_m = known->depth_scale_m;
  }
  return rig;
}

// A camera's pose relative to the world camera: the baseline (metres) and rotation angle (degrees) with standard
// deviations from both cameras' pose deviations (taken as independent; the world camera's are 0 when it is the
// world frame).
nlohmann::json RelativePose(const CameraCalibration& camera, const CameraCalibration& world_camera) {
  const Eigen::Isometry3d relative = world_camera.world_from_camera.inverse() * camera.world_from_camera;
  const Eigen::Vector3d baseline = camera.world_from_camera.translation() - world_camera.world_from_camera.translation();
  const Eigen::Vector3d direction = baseline.norm() > 0 ? baseline.normalized() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d position_var =
      camera.position_std_m.cwiseAbs2() + world_camera.position_std_m.cwiseAbs2();
  const double rotation_var = camera.rotation_std_deg.squaredNorm() + world_camera.rotation_std_deg.squaredNorm();
  return {{"to", world_camera.name}, {"baseline_m", baseline.norm()},
          {"baseline_std_m", std::sqrt(direction.cwiseAbs2().dot(position_var))},
          {"rotation_deg", Eigen::AngleAxisd(relative.rotation()).angle() * 180 / M_PI},
          {"rotation_std_deg", std::sqrt(rotation_var)}};
}

// The pictures of one camera in report_dir (its worst and evenly spaced views, histogram, coverage) and its row of
// the summary page; their file names and the coverage go into `report`.
SummaryRow CameraPictures(const CameraCalibration& camera, const Detections& detections, const CalibrateArgs& args,
                          const std::string& report_dir, nlohmann::json* report) {
  SummaryRow row;
  const double magnification =
      args.report_magnification > 0
          ? args.report_magnification
          : std::max(kMinAutoMagnification,
                     std::round(kAutoResidualLengthPx / std::max(camera.rms_px, kMinAutoMagnificationRmsPx)));
  const fs::path dir(report_dir);
  nlohmann::json view_images = nlohmann::json::array();
  const auto& images = detections.images.at(camera.name);
  for (int v : ReportViews(camera, args.report_views)) {
    const ViewResidual& view = camera.views[v];
    const auto image = images.find(view.frame);
    if (image == images.end()) continue;
    const ColorImage picture = DrawViewResiduals(LoadGreyImage(image->second), camera, view, magnification);
    const std::string name = fmt::format("{}_view_{}.png", camera.name, view.frame);
    SaveColorPng(picture, (dir / name).string());
    view_images.push_back(name);
    if (row.worst_view.width == 0) row.worst_view = picture;
  }
  row.histogram = DrawErrorHistogram(camera);
  SaveColorPng(row.histogram, (dir / (camera.name + "_histogram.png")).string());
  (*report)["view_images"] = view_images;
  (*report)["histogram_image"] = camera.name + "_histogram.png";
  (*report)["residual_magnification"] = magnification;
  const auto background = detections.backgrounds.find(camera.name);
  if (background != detections.backgrounds.end()) {
    const Coverage coverage = DrawCoverage(background->second, camera);
    SaveColorPng(coverage.image, (dir / (camera.name + "_coverage.png")).string());
    (*report)["coverage_image"] = camera.name + "_coverage.png";
    (*report)["coverage_fraction"] = coverage.fraction;
    row.coverage = coverage.image;
  }
  return row;
}

// One camera's entry in report.json (its pictures written into report_dir).
nlohmann::json CameraReport(const CameraCalibration& camera, const CameraCalibration& world_camera,
                            const Detections& detections, const CalibrateArgs& args, const std::string& report_dir,
                            SummaryRow* row) {
  const Eigen::Matrix4d pose = camera.world_from_camera.matrix();
  std::vector<std::vector<double>> rows(4, std::vector<double>(4));
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) rows[r][c] = pose(r, c);
  }
  nlohmann::json views = nlohmann::json::array();
  for (const ViewResidual& view : camera.views) {
    views.push_back({{"frame", view.frame}, {"points", view.point_ids.size()}, {"rms_px", view.rms_px}});
  }
  const CameraIntrinsics& k = camera.intrinsics;
  const auto& s = camera.intrinsics_std;
  nlohmann::json report = {
      {"name", camera.name},
      {"rms_px", camera.rms_px},
      {"views_used", camera.views_used},
      {"views_without_target", camera.views_without_target},
      {"observations", camera.observations},
      {"outliers", camera.outliers},
      {"outlier_threshold_px", camera.outlier_threshold_px},
      {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
                      {"distortion_k1_k2_p1_p2_k3", k.distortion}}},
      {"intrinsics_std", {{"fx", s[0]}, {"fy", s[1]}, {"cx", s[2]}, {"cy", s[3]},
                          {"distortion_k1_k2_p1_p2_k3", {s[4], s[5], s[6], s[7], s[8]}}}},
      {"world_from_camera", rows},
      {"rotation_std_deg", {camera.rotation_std_deg.x(), camera.rotation_std_deg.y(), camera.rotation_std_deg.z()}},
      {"position_std_m", {camera.position_std_m.x(), camera.position_std_m.y(), camera.position_std_m.z()}},
      {"relative_to_world_camera", RelativePose(camera, world_camera)},
      {"views", views}};
  *row = CameraPictures(camera, detections, args, report_dir, &report);
  const nlohmann::json& relative = report["relative_to_world_camera"];
  row->lines = {camera.name,
                fmt::format("RMS {:.3f} px over {} corners, {} views, {} outliers", camera.rms_px, camera.observations,
                            camera.views_used, camera.outliers),
                fmt::format("fx {:.2f} +- {:.2f}  fy {:.2f} +- {:.2f} px", k.fx, s[0], k.fy, s[1]),
                fmt::format("cx {:.2f} +- {:.2f}  cy {:.2f} +- {:.2f} px", k.cx, s[2], k.cy, s[3]),
                fmt::format("image covered: {:.0f} % of {}x{} cells", 100 * report.value("coverage_fraction", 0.0),
                            kCoverageColumns, kCoverageRows),
                fmt::format("to {}: baseline {:.4f} +- {:.4f} m", world_camera.name,
                            relative["baseline_m"].get<double>(), relative["baseline_std_m"].get<double>()),
                fmt::format("  rotation {:.3f} +- {:.3f} deg", relative["rotation_deg"].get<double>(),
                            relative["rotation_std_deg"].get<double>()),
                fmt::format("residuals drawn x{:g}", report["residual_magnification"].get<double>())};
  return report;
}

// The options of the run under their field names (core/options.h): the calibration's, and the detection's.
nlohmann::json OptionsReport(const CalibrationOptions& options, const EpisodeDetectionOptions& detection,
                             const VideoSyncOptions& video) {
  nlohmann::json json = {{"calibration", OptionsJson(options)}, {"detection", OptionsJson(detection.detection)}};
  json["detection"].update(OptionsJson(detection));
  json["video"] = OptionsJson(video);
  return json;
}

// report.json and the residual images in report_dir.
void WriteReport(const CalibrateArgs& args, const CalibrationOptions& options, const std::string& default_camera,
                 const CalibrationResult& result, const Detections& detections, const std::string& report_dir) {
  const std::string world_camera_name = options.world_camera.empty() ? default_camera : options.world_camera;
  const CameraCalibration* world_camera = &result.cameras.front();
  for (const CameraCalibration& camera : result.cameras) {
    if (camera.name == world_camera_name) world_camera = &camera;
  }
  nlohmann::json cameras = nlohmann::json::array();
  std::vector<SummaryRow> rows;
  for (const CameraCalibration& camera : result.cameras) {
    rows.emplace_back();
    cameras.push_back(CameraReport(camera, *world_camera, detections, args, report_dir, &rows.back()));
  }
  SaveColorPng(DrawSummaryPage(fmt::format("p4d calibrate: {}, RMS {:.3f} px (initial {:.3f}), world: {}",
                                           Count(result.cameras.size(), "camera"), result.rms_px, result.initial_rms_px,
                                           ChoiceName(kWorldFrameChoices, options.world)),
                               rows),
               (fs::path(report_dir) / "summary.png").string());
  const nlohmann::json report = {{"command", CommandLine()},
                                 {"tool_version", P4D_VERSION},
                                 {"target", args.target},
                                 {"rig", args.output},
                                 {"world", ChoiceName(kWorldFrameChoices, options.world)},
                                 {"world_camera", world_camera_name},
                                 {"summary_image", "summary.png"},
                                 {"rms_px", result.rms_px},
                                 {"initial_rms_px", result.initial_rms_px},
                                 {"iterations", result.iterations},
                                 {"covariance_ok", result.covariance_ok},
                                 {"corner_noise_px", args.detection.corner_noise_px},
                                 {"detection", detections.json},
                                 {"options", OptionsReport(options, args.detection, args.video)},
                                 {"cameras", cameras}};
  WriteSummary(report, (fs::path(report_dir) / "report.json").string());
}

void RunCalibrate(const CalibrateArgs& args) {
  args.detection.Check();  // before any reading: bad options fail fast
  args.options.Check();
  args.video.Check();
  CheckOption(args.report_magnification >= 0, "calibrate", "report_magnification", args.report_magnification,
              "must be >= 0 (0 = auto)");
  CheckOption(args.report_views >= 0, "calibrate", "report_views", args.report_views, "must be >= 0");
  CalibrationInput input;
  input.target = ReadTarget(args.target);
  std::optional<Rig> input_rig;
  const std::vector<CameraSource> sources = CameraSources(args, &input_rig);
  const CalibrationOptions options = WorldOptions(args, input.target, sources);
  std::vector<std::string> inputs = {args.target};
  if (!args.given_rig.empty()) inputs.push_back(args.given_rig);
  if (!args.input.empty()) inputs.push_back((fs::path(args.input) / "rig.yaml").string());
  for (const CameraSource& source : sources) inputs.push_back(source.folder.string());
  for (const std::string& entry : args.timestamps) inputs.push_back(entry.substr(entry.find('=') + 1));
  // The rig's folder is created when missing (with the report folder beside it).
  const fs::path rig_folder = fs::absolute(args.output).parent_path();
  std::error_code error;
  if (fs::is_directory(rig_folder, error)) {
    CheckOutputFile("-o", args.output, inputs);
  } else {
    CheckOutputFolder("-o", rig_folder.string(), inputs);
  }
  const std::string report_dir =
      args.report.empty() ? (fs::path(args.output).parent_path() / (fs::path(args.output).stem().string() + "_report")).string()
                          : args.report;
  CheckOutputFolder("--report", report_dir, inputs);

  ProgressBar progress;
  const Detections detections = DetectCameras(args, options, sources, input_rig, &progress, &input);
  CalibrationResult result = RunCalibration(input, options, &progress);
  if (options.world == WorldFrame::kTag) {
    ChangeWorldFrame(LocateWorldTag(result.cameras, detections.world_tag_corners, args.world_tag_size_m).inverse(),
                     &result);
  }

  const Rig rig = WithInputDepthScales(result.rig, input_rig);
  fs::create_directories(report_dir);
  WriteReport(args, options, sources[0].name, result, detections, report_dir);
  fs::create_directories(fs::absolute(args.output).parent_path());
  WriteRig(rig, args.output);  // last: a rig file exists only for a finished calibration
  for (const CameraCalibration& camera : result.cameras) {
    Log("calibrate", fmt::format("{}: RMS {:.3f} px, {} views, fx {:.2f} ± {:.2f}, fy {:.2f} ± {:.2f}, {} outliers",
                                 camera.name, camera.rms_px, camera.views_used, camera.intrinsics.fx,
                                 camera.intrinsics_std[0], camera.intrinsics.fy, camera.intrinsics_std[1],
                                 camera.outliers));
  }
  fmt::print("wrote {} ({}, RMS {:.3f} px) and the report in {}\n", args.output, Count(rig.cameras.size(), "camera"),
             result.rms_px, report_dir);
}

}  // namespace

void AddCalibrateCommand(CLI::App* app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app->add_subcommand(
      "calibrate", "Calibrate a fixed multi-camera rig from images or videos of an AprilTag grid, a chessboard, a "
                   "ChArUco board or a Kalibr AprilGrid (Kalibr's target file as it is): detection, Ceres bundle "
                   "adjustment, rig file and a report (JSON, per camera its views' residuals, an error "
                   "histogram and a coverage map, and a one-page summary.png).");
  sub->add_option("INPUT", args->input,
                  "An episode (rig.yaml + <camera>/rgb/) or a folder with one folder of images per camera; images "
                  "with the same frame number were taken at the same time");
  sub->add_option("--camera", args->camera_dirs,
                  "Camera images as NAME=FOLDER or a video as NAME=FILE (any container OpenCV's FFmpeg backend "
                  "reads; repeatable; instead of INPUT's layout)");
  sub->add_option("--timestamps", args->timestamps,
                  "Frame times of the --camera videos, frames of different cameras paired by time: one caliscope CSV "
                  "(sync_index,cam_id,frame_time; cam_id = the trailing digits of the video's file stem, else of the "
                  "camera's name), or NAME=FILE per camera (a frame,time_s CSV, one row per frame in order)");
  sub->add_option("--target", args->target, "Target file (YAML, docs/formats.md)")->required();
  sub->add_option("-o,--output", args->output, "Output rig file")->required();
  sub->add_option("--report", args->report, "Report folder (default: <output stem>_report next to the rig)");
  sub->add_option("--report-magnification", args->report_magnification,
                  "Residual vectors are drawn this many times longer, >= 0 (0 = auto: the RMS error as 10 px)")
      ->capture_default_str();
  sub->add_option("--report-views", args->report_views,
                  "Views drawn per camera with their own corners, >= 0 (the worst first, then evenly spaced)")
      ->capture_default_str();
  AddOptionFlags(sub, &args->detection.detection);
  AddOptionFlags(sub, &args->options);
  AddOptionFlags(sub, &args->detection);
  AddOptionFlags(sub, &args->video);
  sub->add_option("--world-tag-size-m", args->world_tag_size_m, "--world tag: its black square's edge, metres");
  sub->add_option("--given-rig", args->given_rig, "--world given: rig file with the world camera's world_from_camera");
  sub->callback([args] {
    // A failed calibration writes no rig; one already at -o (an earlier run's) is kept, and the message says so.
    std::error_code error;
    const bool existed = !args->output.empty() && fs::is_regular_file(args->output, error);
    try {
      RunCalibrate(*args);
    } catch (const InputError& e) {
      if (!existed) throw;
      throw InputError(std::string(e.what()) + " (" + args->output + " is left as it was: an earlier run's rig)");
    }
  });
}

}  // namespace p4d::cli
