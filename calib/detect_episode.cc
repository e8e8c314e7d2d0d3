#include "calib/detect_episode.h"

#include <filesystem>
#include <string>
#include <utility>

#include "core/error.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

// Frame numbers in file names have at most this many digits (any such number fits an int64_t).
constexpr size_t kMaxFrameDigits = 18;

// Adds one observation's tag counts to a camera's.
void AddCounts(const TargetObservation& o, CameraDetectionCounts* counts) {
  counts->tags_accepted += o.tags_accepted;
  counts->tags_rejected_hamming += o.tags_rejected_hamming;
  counts->tags_rejected_margin += o.tags_rejected_margin;
  counts->tags_rejected_border += o.tags_rejected_border;
  counts->tags_rejected_duplicate += o.tags_rejected_duplicate;
  counts->tags_other_ids += o.tags_other_ids;
  counts->tags_refined += o.tags_refined;
  counts->images_with_target += o.empty() ? 0 : 1;
}

}  // namespace

void EpisodeDetectionOptions::Check() const {
  detection.Check();
  CheckFields(*this, "EpisodeDetectionOptions");
}

std::map<int64_t, std::string> ListFrameImages(const std::string& folder) {
  if (!fs::is_directory(folder)) throw InputError(folder, "images", "a folder of images", "no such folder");
  std::map<int64_t, std::string> images;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
    // The frame number is the stem's trailing digits: 000012.png, left12.jpg.
    const std::string stem = entry.path().stem().string();
    const size_t digits = stem.find_last_not_of("0123456789") + 1;  // npos + 1 == 0: all digits
    if (digits >= stem.size() || stem.size() - digits > kMaxFrameDigits) {
      throw InputError(entry.path().string(), "file name", "a name ending in a frame number (000012.png, left12.jpg)",
                       "'" + stem + "'");
    }
    const int64_t frame = std::stoll(stem.substr(digits));
    if (images.count(frame)) {
      throw InputError(entry.path().string(), "frame number", "one image per frame number",
                       "a second image of frame " + std::to_string(frame) + " (" +
                           fs::path(images[frame]).filename().string() + ")");
    }
    images[frame] = entry.path().string();
  }
  if (images.empty()) throw InputError(folder, "images", "PNG or JPEG images", "none");
  return images;
}

EpisodeDetector::EpisodeDetector(const CalibrationTarget& target, const EpisodeDetectionOptions& options)
    : target_(target), options_(options), noise_{options.noise_seed} {
  options_.Check();
  if (target_.type == CalibrationTarget::Type::kAprilTagGrid) {
    detector_ = std::make_unique<AprilTagDetector>(target_.family, options_.detection);
  }
}

EpisodeDetector::~EpisodeDetector() = default;

CameraDetections EpisodeDetector::Detect(const std::string& name, const std::map<int64_t, std::string>& images,
                                         Progress* progress) {
  CameraDetections found;
  CalibrationCameraInput& camera = found.camera;
  camera.name = name;
  found.counts.images = static_cast<int64_t>(images.size());
  size_t best_points = 0;
  std::string first_image;
  // Chessboards: views in which a board with more inner corners than the target's was found too. OpenCV finds a
  // spurious larger pattern in the odd view (the board's border); in most views, the target file is wrong.
  int detected_views = 0, larger_views = 0;
  std::string larger_example, larger_size;
  ProgressStart(progress, "detect " + name, static_cast<int64_t>(images.size()));
  for (const auto& [frame, path] : images) {
    GreyImage image = LoadGreyImage(path);
    if (first_image.empty()) {
      first_image = path;
      camera.width = image.width;
      camera.height = image.height;
    } else if (image.width != camera.width || image.height != camera.height) {
      throw InputError(path, "image size",
                       std::to_string(camera.width) + "x" + std::to_string(camera.height) + " like " + first_image,
                       std::to_string(image.width) + "x" + std::to_string(image.height));
    }
    CalibrationView view;
    view.frame = frame;
    view.observation = DetectTarget(target_, image, options_.detection, detector_.get());
    if (view.observation.larger_rows > 0) {
      ++larger_views;
      larger_example = path;
      larger_size = std::to_string(view.observation.larger_rows) + " x " + std::to_string(view.observation.larger_cols);
    }
    detected_views += !view.observation.empty();
    if (options_.corner_noise_px > 0) {
      for (Eigen::Vector2d& pixel : view.observation.pixels) {
        pixel += options_.corner_noise_px * Eigen::Vector2d(noise_.Normal(), noise_.Normal());
      }
    }
    AddCounts(view.observation, &found.counts);
    if (view.observation.point_ids.size() > best_points) {
      best_points = view.observation.point_ids.size();
      found.best_image = std::move(image);
    }
    for (const TagDetection& tag : view.observation.other_tags) {
      if (tag.id == options_.world_tag_id) found.world_tag_corners.push_back(tag.corners);
    }
    camera.views.push_back(std::move(view));
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  if (detected_views > 0 && 2 * larger_views > detected_views) {
    throw InputError(larger_example, "chessboard",
                     "a board of the target's " + std::to_string(target_.rows) + " x " + std::to_string(target_.cols) +
                         " inner corners (rows x cols)",
                     "a board of at least " + larger_size + " in " + std::to_string(larger_views) + " of " +
                         std::to_string(detected_views) + " views: the target file does not match the board");
  }
  return found;
}

}  // namespace p4d
