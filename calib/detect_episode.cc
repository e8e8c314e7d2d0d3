#include "calib/detect_episode.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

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

// Whether `observation` shows the target moved less than `min_motion_px` (median over the points both show, at
// least kMinSharedPoints of them) since `previous`.
constexpr size_t kMinSharedPoints = 4;

bool TargetStill(const TargetObservation& previous, const TargetObservation& observation, double min_motion_px) {
  std::map<int, Eigen::Vector2d> before;
  for (size_t i = 0; i < previous.point_ids.size(); ++i) before[previous.point_ids[i]] = previous.pixels[i];
  std::vector<double> moved_px;
  for (size_t i = 0; i < observation.point_ids.size(); ++i) {
    const auto found = before.find(observation.point_ids[i]);
    if (found != before.end()) moved_px.push_back((observation.pixels[i] - found->second).norm());
  }
  if (moved_px.size() < kMinSharedPoints) return false;
  std::nth_element(moved_px.begin(), moved_px.begin() + moved_px.size() / 2, moved_px.end());
  return moved_px[moved_px.size() / 2] < min_motion_px;
}

// AprilTag grids: a view's tags fit a layout of `cols` columns when one homography maps grid cells (tag index =
// id - first_id at row index / cols, column index % cols) onto the tags' centres within this many median tag edges.
constexpr double kLayoutToleranceEdges = 0.5;
// A view contradicts the target's layout when another column count explains at least this many more of its tags
// (and kLayoutMinExtraFraction of them) than the target's layout explains of the tags on the target.
constexpr int kLayoutMinExtraTags = 2;
constexpr double kLayoutMinExtraFraction = 0.1;
// Column counts tried: up to this many, or the largest tag index + 1 when smaller.
constexpr int kLayoutMaxCols = 64;
// Tags decoded with ids this far past the target's last id may still be of the board (a larger grid).
constexpr int kLayoutMaxExtraIds = 1024;
// Fewer tags than this in a view say nothing about the layout (a homography needs 4).
constexpr size_t kLayoutMinTags = 4;

struct GridTag {
  int index = 0;            // id - first_id
  Eigen::Vector2d centre;   // pixels
};

// How many of `tags` one RANSAC homography from the grid cells of a `cols`-column layout explains.
int TagsFittingLayout(const std::vector<GridTag>& tags, int cols, double tolerance_px) {
  if (tags.size() < kLayoutMinTags) return 0;
  std::vector<cv::Point2d> cells, centres;
  for (const GridTag& tag : tags) {
    cells.emplace_back(tag.index % cols, tag.index / cols);
    centres.emplace_back(tag.centre.x(), tag.centre.y());
  }
  std::vector<unsigned char> inliers;
  const cv::Mat homography = cv::findHomography(cells, centres, cv::RANSAC, tolerance_px, inliers);
  if (homography.empty()) return 0;
  return static_cast<int>(std::count(inliers.begin(), inliers.end(), 1));
}

// The view's target tags (from its corner points) and the other decoded tags that may be of a larger board.
std::vector<GridTag> ViewTags(const CalibrationTarget& target, const TargetObservation& observation, int world_tag_id,
                              double* median_edge_px, size_t* on_target) {
  std::map<int, std::vector<Eigen::Vector2d>> corners;
  for (size_t i = 0; i < observation.point_ids.size(); ++i) corners[observation.point_ids[i] / 4].push_back(observation.pixels[i]);
  std::vector<GridTag> tags;
  std::vector<double> edges;
  for (const auto& [index, points] : corners) {
    if (points.size() != 4) continue;
    tags.push_back({index, (points[0] + points[1] + points[2] + points[3]) / 4});
    edges.push_back((points[1] - points[0]).norm());
  }
  *on_target = tags.size();
  for (const TagDetection& tag : observation.other_tags) {
    const int index = tag.id - target.first_id;
    if (tag.id == world_tag_id || index < 0 || index >= target.num_tags() + kLayoutMaxExtraIds) continue;
    tags.push_back({index, (tag.corners[0] + tag.corners[1] + tag.corners[2] + tag.corners[3]) / 4});
    edges.push_back((tag.corners[1] - tag.corners[0]).norm());
  }
  std::sort(edges.begin(), edges.end());
  *median_edge_px = edges.empty() ? 0 : edges[edges.size() / 2];
  return tags;
}

// A layout found in a view that differs from the target's: rows x cols; 0 x 0 when the view agrees or says nothing.
std::pair<int, int> ContradictingLayout(const CalibrationTarget& target, const TargetObservation& observation,
                                        int world_tag_id) {
  double edge_px = 0;
  size_t on_target = 0;
  const std::vector<GridTag> tags = ViewTags(target, observation, world_tag_id, &edge_px, &on_target);
  if (on_target < kLayoutMinTags) return {0, 0};
  const double tolerance_px = kLayoutToleranceEdges * edge_px;
  const std::vector<GridTag> target_tags(tags.begin(), tags.begin() + static_cast<std::ptrdiff_t>(on_target));
  const int given = TagsFittingLayout(target_tags, target.cols, tolerance_px);
  int max_index = 0;
  for (const GridTag& tag : tags) max_index = std::max(max_index, tag.index);
  int best = given, best_cols = 0;
  for (int cols = 1; cols <= std::min(kLayoutMaxCols, max_index + 1); ++cols) {
    const int fitting = TagsFittingLayout(tags, cols, tolerance_px);
    if (fitting > best) best = fitting, best_cols = cols;
  }
  const int needed = std::max(kLayoutMinExtraTags, static_cast<int>(kLayoutMinExtraFraction * given));
  if (best_cols == 0 || best - given < needed) return {0, 0};
  return {max_index / best_cols + 1, best_cols};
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
  if (target_.is_tag_grid()) {
    detector_ = std::make_unique<AprilTagDetector>(target_.family, options_.detection, target_.tag_border_bits());
  }
}

EpisodeDetector::~EpisodeDetector() = default;

// Per camera, what the views told about the target file beyond their points (checked once all are seen).
struct EpisodeDetector::Tally {
  std::string first_source;  // the first image (or the video) for messages about the image size
  // Chessboards: views in which a board with more inner corners than the target's was found too. OpenCV finds a
  // spurious larger pattern in the odd view (the board's border); in most views, the target file is wrong.
  int detected_views = 0, larger_views = 0;
  std::string larger_example, larger_size;
  // AprilTag grids: views whose tags fit another grid layout better than the target's.
  int other_layout_views = 0;
  std::string other_layout_example, other_layout;
  size_t best_points = 0;
  std::optional<TargetObservation> last_used;  // min_board_motion_px: the last view used with the target
};

void EpisodeDetector::AddView(const std::string& source, int64_t frame, GreyImage image, Tally* tally,
                              CameraDetections* found) {
  CalibrationCameraInput& camera = found->camera;
  if (tally->first_source.empty()) {
    tally->first_source = source;
    camera.width = image.width;
    camera.height = image.height;
  } else if (image.width != camera.width || image.height != camera.height) {
    throw InputError(source, "image size",
                     std::to_string(camera.width) + "x" + std::to_string(camera.height) + " like " +
                         tally->first_source,
                     std::to_string(image.width) + "x" + std::to_string(image.height));
  }
  CalibrationView view;
  view.frame = frame;
  view.observation = DetectTarget(target_, image, options_.detection, detector_.get());
  if (view.observation.larger_rows > 0) {
    ++tally->larger_views;
    tally->larger_example = source;
    tally->larger_size =
        std::to_string(view.observation.larger_rows) + " x " + std::to_string(view.observation.larger_cols);
  }
  tally->detected_views += !view.observation.empty();
  if (target_.type == CalibrationTarget::Type::kAprilTagGrid) {
    const std::pair<int, int> layout = ContradictingLayout(target_, view.observation, options_.world_tag_id);
    if (layout.first > 0) {
      ++tally->other_layout_views;
      tally->other_layout_example = source;
      tally->other_layout = std::to_string(layout.first) + " x " + std::to_string(layout.second);
    }
  }
  if (options_.corner_noise_px > 0) {
    for (Eigen::Vector2d& pixel : view.observation.pixels) {
      pixel += options_.corner_noise_px * Eigen::Vector2d(noise_.Normal(), noise_.Normal());
    }
  }
  AddCounts(view.observation, &found->counts);
  if (view.observation.point_ids.size() > tally->best_points) {
    tally->best_points = view.observation.point_ids.size();
    found->best_image = std::move(image);
  }
  for (const TagDetection& tag : view.observation.other_tags) {
    if (tag.id == options_.world_tag_id) found->world_tag_corners.push_back(tag.corners);
  }
  if (options_.min_board_motion_px > 0 && !view.observation.empty()) {
    if (tally->last_used && TargetStill(*tally->last_used, view.observation, options_.min_board_motion_px)) {
      ++found->counts.views_still;
      return;
    }
    tally->last_used = view.observation;
  }
  camera.views.push_back(std::move(view));
}

void EpisodeDetector::CheckTally(const Tally& tally) const {
  if (tally.detected_views > 0 && 2 * tally.larger_views > tally.detected_views) {
    throw InputError(tally.larger_example, "chessboard",
                     "a board of the target's " + std::to_string(target_.rows) + " x " + std::to_string(target_.cols) +
                         " inner corners (rows x cols)",
                     "a board of at least " + tally.larger_size + " in " + std::to_string(tally.larger_views) +
                         " of " + std::to_string(tally.detected_views) +
                         " views: the target file does not match the board");
  }
  if (tally.detected_views > 0 && 2 * tally.other_layout_views > tally.detected_views) {
    throw InputError(tally.other_layout_example, "AprilTag grid",
                     "tags laid out as the target's " + std::to_string(target_.rows) + " x " +
                         std::to_string(target_.cols) + " grid (rows x cols, ids " + std::to_string(target_.first_id) +
                         ".." + std::to_string(target_.first_id + target_.num_tags() - 1) + ")",
                     "tags laid out as a " + tally.other_layout + " grid in " +
                         std::to_string(tally.other_layout_views) + " of " + std::to_string(tally.detected_views) +
                         " views: the target file does not match the board");
  }
}

CameraDetections EpisodeDetector::Detect(const std::string& name, const std::map<int64_t, std::string>& images,
                                         Progress* progress) {
  CameraDetections found;
  found.camera.name = name;
  found.counts.images = static_cast<int64_t>(images.size());
  Tally tally;
  ProgressStart(progress, "detect " + name, static_cast<int64_t>(images.size()));
  for (const auto& [frame, path] : images) {
    AddView(path, frame, LoadGreyImage(path), &tally, &found);
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  CheckTally(tally);
  return found;
}

CameraDetections EpisodeDetector::DetectVideo(const std::string& name, const std::string& video,
                                              const std::vector<int64_t>& frame_numbers, Progress* progress) {
  return DetectVideoFrames(name, video, &frame_numbers, 1, progress);
}

CameraDetections EpisodeDetector::DetectVideoEvery(const std::string& name, const std::string& video,
                                                   int frame_step, Progress* progress) {
  P4D_CHECK(frame_step >= 1, "frame_step must be >= 1");
  return DetectVideoFrames(name, video, nullptr, frame_step, progress);
}

CameraDetections EpisodeDetector::DetectVideoFrames(const std::string& name, const std::string& video,
                                                    const std::vector<int64_t>* frame_numbers, int frame_step,
                                                    Progress* progress) {
  cv::VideoCapture capture(video, cv::CAP_FFMPEG);
  if (!capture.isOpened()) throw InputError(video, "video", "a video OpenCV's FFmpeg backend reads", "unreadable");
  CameraDetections found;
  found.camera.name = name;
  Tally tally;
  int64_t used = 0;
  if (frame_numbers != nullptr) {
    for (int64_t number : *frame_numbers) used += number >= 0 ? 1 : 0;
  } else {
    // FFmpeg's frame count from the container: an estimate, for the progress only.
    const auto estimated = static_cast<int64_t>(std::max(0.0, capture.get(cv::CAP_PROP_FRAME_COUNT)));
    used = (estimated + frame_step - 1) / frame_step;
  }
  ProgressStart(progress, "detect " + name, used);
  cv::Mat bgr, grey;
  size_t index = 0;
  bool more_frames = false;
  // One frame at a time (frames skipped are grabbed, not converted): memory independent of the video's length.
  for (; capture.grab(); ++index) {
    if (frame_numbers != nullptr && index >= frame_numbers->size()) {
      more_frames = true;
      break;
    }
    const int64_t number =
        frame_numbers != nullptr ? (*frame_numbers)[index] : (index % frame_step == 0 ? int64_t(index) : -1);
    if (number < 0 || !capture.retrieve(bgr)) continue;
    if (bgr.channels() == 1) {
      grey = bgr;
    } else {
      cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    }
    GreyImage image;
    image.width = grey.cols;
    image.height = grey.rows;
    image.data.assign(grey.data, grey.data + grey.total());
    AddView(video + " frame " + std::to_string(index), number, std::move(image), &tally, &found);
    ++found.counts.images;
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  if (frame_numbers != nullptr && (more_frames || index != frame_numbers->size())) {
    throw InputError(video, "frames", std::to_string(frame_numbers->size()) + " (one per frame time)",
                     more_frames ? "more" : std::to_string(index));
  }
  if (index == 0) throw InputError(video, "frames", "at least one frame", "none");
  CheckTally(tally);
  return found;
}

}  // namespace p4d
