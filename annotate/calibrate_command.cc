// p4d calibrate INPUT --target TARGET -o rig.yaml: detection, Ceres rig calibration, rig file and report.
#include <filesystem>
#include <map>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "calib/calibrate.h"
#include "calib/detect.h"
#include "calib/report.h"
#include "core/error.h"
#include "core/random.h"
#include "geometry/image.h"
#include "geometry/rig.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct CalibrateArgs {
  std::string input;
  std::vector<std::string> camera_dirs;  // NAME=DIR
  std::string target;
  std::string output;
  std::string report;
  std::string given_rig;
  int world_tag_id = -1;
  double world_tag_size_m = 0;
  double corner_noise_px = 0;
  uint64_t noise_seed = 0;
  double report_magnification = 0;  // 0 = auto: the RMS residual drawn 10 px long
  DetectionOptions detection;
  CalibrationOptions options;
};

// Image files of a folder keyed by frame number (file stems are frame numbers, as in episodes).
std::map<int64_t, fs::path> ListImages(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw InputError(folder.string(), "images", "a folder of images", "no such folder");
  std::map<int64_t, fs::path> images;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
    // The frame number is the stem's trailing digits: 000012.png, left12.jpg.
    const std::string stem = entry.path().stem().string();
    const size_t digits = stem.find_last_not_of("0123456789") + 1;  // npos + 1 == 0: all digits
    if (digits >= stem.size() || stem.size() - digits > 18) {
      throw InputError(entry.path().string(), "file name", "a name ending in a frame number (000012.png, left12.jpg)",
                       "'" + stem + "'");
    }
    const int64_t frame = std::stoll(stem.substr(digits));
    if (images.count(frame)) {
      throw InputError(entry.path().string(), "frame number", "one image per frame number",
                       "a second image of frame " + std::to_string(frame) + " (" + images[frame].filename().string() + ")");
    }
    images[frame] = entry.path();
  }
  if (images.empty()) throw InputError(folder.string(), "images", "PNG or JPEG images", "none");
  return images;
}

struct CameraSource {
  std::string name;
  fs::path folder;
};

std::vector<CameraSource> CameraSources(const CalibrateArgs& args, std::optional<Rig>* input_rig) {
  std::vector<CameraSource> sources;
  if (!args.camera_dirs.empty()) {
    for (const std::string& spec : args.camera_dirs) {
      const size_t eq = spec.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size()) {
        throw InputError("--camera", "value", "NAME=FOLDER", "'" + spec + "'");
      }
      sources.push_back({spec.substr(0, eq), spec.substr(eq + 1)});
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

void RunCalibrate(const CalibrateArgs& args) {
  args.detection.Check();  // the calibration options are checked by RunCalibration, after --world tag is mapped
  CheckOption(args.corner_noise_px >= 0, "calibrate", "corner_noise_px", args.corner_noise_px, "must be >= 0");
  CheckOption(args.report_magnification >= 0, "calibrate", "report_magnification", args.report_magnification,
              "must be >= 0 (0 = auto)");
  CalibrationInput input;
  input.target = ReadTarget(args.target);
  std::optional<Rig> input_rig;
  const std::vector<CameraSource> sources = CameraSources(args, &input_rig);
  CalibrationOptions options = args.options;
  const bool world_tag = options.world == "tag";
  if (world_tag) {
    if (args.world_tag_id < 0 || !(args.world_tag_size_m > 0 && args.world_tag_size_m < 1)) {
      throw InputError("calibrate: --world tag needs --world-tag-id N and --world-tag-size-m (metres, < 1)");
    }
    if (input.target.type != CalibrationTarget::Type::kAprilTagGrid) {
      throw InputError("calibrate: --world tag needs an AprilTag target (the world tag is found by the same detector)");
    }
    if (args.world_tag_id >= input.target.first_id && args.world_tag_id < input.target.first_id + input.target.num_tags()) {
      throw InputError("calibrate: --world-tag-id " + std::to_string(args.world_tag_id) +
                       " is a tag of the moving target; the world tag must have another id");
    }
    options.world = "camera";
  }
  if (options.world == "given") {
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

  std::unique_ptr<AprilTagDetector> detector;
  if (input.target.type == CalibrationTarget::Type::kAprilTagGrid) {
    detector = std::make_unique<AprilTagDetector>(input.target.family, args.detection);
  }
  std::map<std::string, GreyImage> backgrounds;  // per camera: the image with the most target points
  nlohmann::json detection_json = nlohmann::json::array();
  Random noise{args.noise_seed};
  std::vector<std::vector<std::array<Eigen::Vector2d, 4>>> world_tag_corners;
  ProgressBar progress;
  for (const CameraSource& source : sources) {
    const std::map<int64_t, fs::path> images = ListImages(source.folder);
    CalibrationCameraInput camera;
    camera.name = source.name;
    if (options.fix_intrinsics) {
      const RigCamera* known = input_rig ? input_rig->Find(source.name) : nullptr;
      if (known == nullptr) {
        throw InputError(args.input + "/rig.yaml", "cameras", "intrinsics of camera '" + source.name +
                         "' (--fix-intrinsics)", "none");
      }
      camera.known_intrinsics = known->intrinsics;
    }
    int accepted = 0, hamming = 0, margin = 0, border = 0, duplicate = 0, other = 0, refined = 0, seen = 0;
    size_t best_points = 0;
    std::string first_image;
    std::vector<std::array<Eigen::Vector2d, 4>> tag_corners;
    ProgressStart(&progress, "detect " + source.name, static_cast<int64_t>(images.size()));
    for (const auto& [frame, path] : images) {
      GreyImage image = LoadGreyImage(path.string());
      if (first_image.empty()) {
        first_image = path.string();
        camera.width = image.width;
        camera.height = image.height;
      } else if (image.width != camera.width || image.height != camera.height) {
        throw InputError(path.string(), "image size",
                         fmt::format("{}x{} like {}", camera.width, camera.height, first_image),
                         fmt::format("{}x{}", image.width, image.height));
      }
      CalibrationView view;
      view.frame = frame;
      view.observation = DetectTarget(input.target, image, args.detection, detector.get());
      if (args.corner_noise_px > 0) {
        for (Eigen::Vector2d& pixel : view.observation.pixels) {
          pixel += args.corner_noise_px * Eigen::Vector2d(noise.Normal(), noise.Normal());
        }
      }
      const TargetObservation& o = view.observation;
      accepted += o.tags_accepted;
      hamming += o.tags_rejected_hamming;
      margin += o.tags_rejected_margin;
      border += o.tags_rejected_border;
      duplicate += o.tags_rejected_duplicate;
      other += o.tags_other_ids;
      refined += o.tags_refined;
      seen += o.empty() ? 0 : 1;
      if (o.point_ids.size() > best_points) {
        best_points = o.point_ids.size();
        backgrounds[source.name] = std::move(image);
      }
      for (const TagDetection& tag : view.observation.other_tags) {
        if (tag.id == args.world_tag_id) tag_corners.push_back(tag.corners);
      }
      camera.views.push_back(std::move(view));
      ProgressAdvance(&progress);
    }
    ProgressFinish(&progress);
    detection_json.push_back({{"camera", source.name}, {"images", images.size()}, {"images_with_target", seen},
                              {"tags_accepted", accepted}, {"tags_refined", refined},
                              {"tags_rejected_hamming", hamming}, {"tags_rejected_margin", margin},
                              {"tags_rejected_border", border}, {"tags_rejected_duplicate", duplicate},
                              {"tags_other_ids", other}});
    input.cameras.push_back(std::move(camera));
    world_tag_corners.push_back(std::move(tag_corners));
  }

  CalibrationResult result = RunCalibration(input, options, &progress);
  if (world_tag) {
    const Eigen::Isometry3d tag_from_world = LocateWorldTag(result.cameras, world_tag_corners, args.world_tag_size_m).inverse();
    for (size_t c = 0; c < result.cameras.size(); ++c) {
      result.cameras[c].world_from_camera = tag_from_world * result.cameras[c].world_from_camera;
      result.rig.cameras[c].static_world_from_camera = result.cameras[c].world_from_camera;
    }
    for (auto& [frame, pose] : result.world_from_board) pose = tag_from_world * pose;
  }

  // The rig: keep what the input rig knew beyond calibration (depth scales).
  Rig rig = result.rig;
  for (RigCamera& camera : rig.cameras) {
    const RigCamera* known = input_rig ? input_rig->Find(camera.name) : nullptr;
    if (known != nullptr) camera.depth_scale_m = known->depth_scale_m;
  }
  const std::string report_dir =
      args.report.empty() ? (fs::path(args.output).parent_path() / (fs::path(args.output).stem().string() + "_report")).string()
                          : args.report;
  fs::create_directories(report_dir);
  nlohmann::json cameras = nlohmann::json::array();
  for (const CameraCalibration& camera : result.cameras) {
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
    cameras.push_back(
        {{"name", camera.name},
         {"rms_px", camera.rms_px},
         {"views_used", camera.views_used},
         {"views_without_target", camera.views_without_target},
         {"observations", camera.observations},
         {"outliers", camera.outliers},
         {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
                         {"distortion_k1_k2_p1_p2_k3", k.distortion}}},
         {"intrinsics_std", {{"fx", s[0]}, {"fy", s[1]}, {"cx", s[2]}, {"cy", s[3]},
                             {"distortion_k1_k2_p1_p2_k3", {s[4], s[5], s[6], s[7], s[8]}}}},
         {"world_from_camera", rows},
         {"rotation_std_deg", {camera.rotation_std_deg.x(), camera.rotation_std_deg.y(), camera.rotation_std_deg.z()}},
         {"position_std_m", {camera.position_std_m.x(), camera.position_std_m.y(), camera.position_std_m.z()}},
         {"residual_image", camera.name + "_residuals.png"},
         {"views", views}});
    const auto background = backgrounds.find(camera.name);
    if (background != backgrounds.end()) {
      const double magnification =
          args.report_magnification > 0 ? args.report_magnification : std::max(1.0, std::round(10.0 / std::max(camera.rms_px, 1e-3)));
      SaveColorPng(DrawResiduals(background->second, camera, magnification),
                   (fs::path(report_dir) / (camera.name + "_residuals.png")).string());
    }
  }
  const nlohmann::json report = {{"command", CommandLine()},
                                 {"tool_version", P4D_VERSION},
                                 {"target", args.target},
                                 {"rig", args.output},
                                 {"world", world_tag ? std::string("tag") : options.world},
                                 {"world_camera", options.world_camera.empty() ? sources[0].name : options.world_camera},
                                 {"rms_px", result.rms_px},
                                 {"initial_rms_px", result.initial_rms_px},
                                 {"iterations", result.iterations},
                                 {"covariance_ok", result.covariance_ok},
                                 {"corner_noise_px", args.corner_noise_px},
                                 {"detection", detection_json},
                                 {"cameras", cameras}};
  WriteSummary(report, (fs::path(report_dir) / "report.json").string());
  WriteRig(rig, args.output);  // last: a rig file exists only for a finished calibration
  for (const CameraCalibration& camera : result.cameras) {
    Log("calibrate", fmt::format("{}: RMS {:.3f} px, {} views, fx {:.2f} ± {:.2f}, fy {:.2f} ± {:.2f}, {} outliers",
                                 camera.name, camera.rms_px, camera.views_used, camera.intrinsics.fx,
                                 camera.intrinsics_std[0], camera.intrinsics.fy, camera.intrinsics_std[1],
                                 camera.outliers));
  }
  fmt::print("wrote {} ({} cameras, RMS {:.3f} px) and the report in {}\n", args.output, rig.cameras.size(),
             result.rms_px, report_dir);
}

}  // namespace

void AddCalibrateCommand(CLI::App* app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* sub = app->add_subcommand(
      "calibrate", "Calibrate a fixed multi-camera rig from images of an AprilTag grid or a chessboard: detection, "
                   "Ceres bundle adjustment, rig file and a report (JSON and a residual image per camera).");
  sub->add_option("INPUT", args->input,
                  "An episode (rig.yaml + <camera>/rgb/) or a folder with one folder of images per camera; images "
                  "with the same frame number were taken at the same time");
  sub->add_option("--camera", args->camera_dirs, "Camera images as NAME=FOLDER (repeatable; instead of INPUT's layout)");
  sub->add_option("--target", args->target, "Target file (YAML, docs/formats.md)")->required();
  sub->add_option("-o,--output", args->output, "Output rig file")->required();
  sub->add_option("--report", args->report, "Report folder (default: <output stem>_report next to the rig)");
  sub->add_option("--report-magnification", args->report_magnification,
                  "Residual vectors are drawn this many times longer, >= 0 (0 = auto: the RMS error as 10 px)")
      ->capture_default_str();
  DetectionOptions& d = args->detection;
  sub->add_option("--quad-decimate", d.quad_decimate, "libapriltag decimation, [1, 4] (1 for calibration)")
      ->capture_default_str();
  sub->add_option("--max-hamming", d.max_hamming, "Bit errors accepted per tag, [0, 3]")->capture_default_str();
  sub->add_option("--min-decision-margin", d.min_decision_margin, "Tags decoded below this margin are rejected, >= 0")
      ->capture_default_str();
  sub->add_option("--border-margin-px", d.border_margin_px,
                  "Tags with a corner closer than this to the image border are rejected, pixels, >= 0")
      ->capture_default_str();
  sub->add_flag("!--no-refine-corners", d.refine_corners, "Keep libapriltag's corners (no edge refinement)");
  sub->add_option("--threads", d.threads, "libapriltag threads, [1, 64]")->capture_default_str();
  sub->add_option("--subpix-window", d.subpix_window, "Chessboard cornerSubPix half window, pixels, [1, 30]")
      ->capture_default_str();
  CalibrationOptions& o = args->options;
  sub->add_flag("--fix-intrinsics", o.fix_intrinsics, "Hold intrinsics at those of INPUT's rig.yaml");
  sub->add_flag("!--no-k3", o.estimate_k3, "Estimate k1 k2 p1 p2 only (k3 = 0)");
  sub->add_option("--min-views", o.min_views, "Views with the target needed per camera, >= 1")->capture_default_str();
  sub->add_option("--min-points-per-view", o.min_points_per_view, "Target points a view needs, >= 4")
      ->capture_default_str();
  sub->add_option("--min-view-angle-deg", o.min_view_angle_deg,
                  "Board orientations per camera must span this, degrees, >= 0")->capture_default_str();
  sub->add_option("--loss-scale-px", o.loss_scale_px, "Huber loss scale, pixels, > 0")->capture_default_str();
  sub->add_option("--outlier-threshold-px", o.outlier_threshold_px,
                  "Observations beyond this error are removed before the final solve, pixels, > 0")
      ->capture_default_str();
  sub->add_option("--max-iterations", o.max_iterations, "Ceres iterations per solve, >= 1")->capture_default_str();
  sub->add_option("--world", o.world, "World frame: camera, board, given or tag")->capture_default_str();
  sub->add_option("--world-tag-id", args->world_tag_id,
                  "--world tag: id of a tag fixed in the scene (same family, not on the target)");
  sub->add_option("--world-tag-size-m", args->world_tag_size_m, "--world tag: its black square's edge, metres");
  sub->add_option("--world-camera", o.world_camera, "Camera of --world camera / given (default the first)");
  sub->add_option("--world-frame", o.world_frame, "Frame of --world board (-1: the frame most cameras see)")
      ->capture_default_str();
  sub->add_option("--given-rig", args->given_rig, "--world given: rig file with the world camera's world_from_camera");
  sub->add_option("--corner-noise-px", args->corner_noise_px,
                  "Add Gaussian noise of this std. dev. to every detected corner (accuracy studies), pixels, >= 0")
      ->capture_default_str();
  sub->add_option("--noise-seed", args->noise_seed, "Seed of --corner-noise-px")->capture_default_str();
  sub->callback([args] { RunCalibrate(*args); });
}

}  // namespace p4d::cli
