#include "calib/detect.h"

#include <cmath>
#include <map>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <apriltag/apriltag.h>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/apriltag_family.h"
#include "calib/charuco_board.h"
#include "core/error.h"

namespace p4d {

void DetectionOptions::Check() const { CheckFields(*this, "DetectionOptions"); }

struct AprilTagDetector::Impl {
  TagFamilyPtr family{nullptr, nullptr};
  apriltag_detector_t* detector = nullptr;
  ~Impl() {
    if (detector != nullptr) apriltag_detector_destroy(detector);
  }
};

AprilTagDetector::AprilTagDetector(const std::string& family, const DetectionOptions& options, int border_bits)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  if (!IsSupportedTagFamily(family)) {
    throw InputError("AprilTagDetector", "family", SupportedTagFamilies(), "'" + family + "'");
  }
  impl_->family = CreateTagFamily(family, border_bits);
  impl_->detector = apriltag_detector_create();
  // Bits corrected while decoding; acceptance is decided per detection against max_hamming.
  apriltag_detector_add_family_bits(impl_->detector, impl_->family.get(), std::max(options.max_hamming, 0));
  impl_->detector->quad_decimate = static_cast<float>(options.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(options.quad_sigma);
  impl_->detector->refine_edges = options.refine_edges ? 1 : 0;
  impl_->detector->nthreads = options.threads;
}

AprilTagDetector::~AprilTagDetector() = default;

int AprilTagDetector::bits_across() const { return impl_->family->width_at_border; }

std::vector<TagDetection> AprilTagDetector::Detect(const uint8_t* grey, int width, int height) {
  image_u8_t image = {width, height, width, const_cast<uint8_t*>(grey)};
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &image);
  std::vector<TagDetection> out;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* detection = nullptr;
    zarray_get(detections, i, &detection);
    TagDetection tag;
    tag.id = detection->id;
    tag.hamming = detection->hamming;
    tag.decision_margin = detection->decision_margin;
    for (int k = 0; k < 4; ++k) tag.corners[k] = Eigen::Vector2d(detection->p[k][0] - 0.5, detection->p[k][1] - 0.5);
    out.push_back(tag);
  }
  apriltag_detections_destroy(detections);
  return out;
}

std::vector<uint8_t> ToGrey(const ColorImage& image) {
  cv::Mat grey;
  cv::cvtColor(cv::Mat(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), grey,
               cv::COLOR_RGB2GRAY);
  return std::vector<uint8_t>(grey.data, grey.data + grey.total());
}

namespace {

// Bilinear sample of a grey image at (u, v) in pixel-centre coordinates; false outside.
bool Sample(const GreyImage& image, double u, double v, double* value) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= image.width || v0 + 1 >= image.height) return false;
  const double a = u - u0, b = v - v0;
  const uint8_t* p = &image.data[static_cast<size_t>(v0) * image.width + u0];
  *value = (1 - a) * (1 - b) * p[0] + a * (1 - b) * p[1] + (1 - a) * b * p[image.width] + a * b * p[image.width + 1];
  return true;
}

// Sub-pixel refinement of a tag's corners (any cyclic order) from its four outer edges: along each edge, the
// black-to-white crossing of the intensity profile across the edge, within less than one tag bit so that the
// data bits inside the black border do not interfere; a total-least-squares line per edge; corners at the
// intersections of neighbouring lines. Returns false (corners unchanged) when an edge has too few samples or a
// corner would move more than 1.5 px.
bool RefineTagCorners(const GreyImage& image, int bits_across, std::array<Eigen::Vector2d, 4>* corners) {
  const Eigen::Vector2d centre = 0.25 * ((*corners)[0] + (*corners)[1] + (*corners)[2] + (*corners)[3]);
  std::array<Eigen::Vector3d, 4> lines;  // a u + b v + c = 0
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2d a = (*corners)[e], b = (*corners)[(e + 1) % 4];
    const double length = (b - a).norm();
    if (length < 8) return false;
    const Eigen::Vector2d along = (b - a) / length;
    Eigen::Vector2d normal(-along.y(), along.x());
    if (normal.dot(0.5 * (a + b) - centre) < 0) normal = -normal;  // outwards: black inside, white outside
    const double reach = std::min(2.5, 0.45 * length / bits_across);
    const double step = 0.1;
    std::vector<Eigen::Vector2d> points;
    const int samples = std::max(8, static_cast<int>(length));
    for (int k = 0; k < samples; ++k) {
      const double t = 0.15 + 0.7 * (k + 0.5) / samples;
      const Eigen::Vector2d base = a + t * (b - a);
      std::vector<double> profile;
      bool ok = true;
      for (double s = -reach; s <= reach + 1e-9; s += step) {
        double value;
        ok = ok && Sample(image, base.x() + s * normal.x(), base.y() + s * normal.y(), &value);
        profile.push_back(value);
      }
      if (!ok) continue;
      const auto [low, high] = std::minmax_element(profile.begin(), profile.end());
      if (*high - *low < 20) continue;  // no contrast
      const double level = 0.5 * (*low + *high);
      // The crossing nearest the current edge (s = 0), going from dark to bright outwards.
      double best_s = 1e9;
      for (size_t i = 0; i + 1 < profile.size(); ++i) {
        if (profile[i] < level && profile[i + 1] >= level) {
          const double s = -reach + step * (i + (level - profile[i]) / (profile[i + 1] - profile[i]));
          if (std::abs(s) < std::abs(best_s)) best_s = s;
        }
      }
      if (std::abs(best_s) < reach) points.push_back(base + best_s * normal);
    }
    if (points.size() < 6) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector2d& p : points) scatter += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(scatter);
    const Eigen::Vector2d line_normal = eigen.eigenvectors().col(0);  // smallest eigenvalue
    lines[e] = Eigen::Vector3d(line_normal.x(), line_normal.y(), -line_normal.dot(mean));
  }
  std::array<Eigen::Vector2d, 4> refined;
  for (int k = 0; k < 4; ++k) {
    // Corner k joins edge k - 1 (ending at it) and edge k (starting at it).
    const Eigen::Vector3d point = lines[(k + 3) % 4].cross(lines[k]);
    if (std::abs(point.z()) < 1e-12) return false;
    refined[k] = point.head<2>() / point.z();
    if ((refined[k] - (*corners)[k]).norm() > 1.5) return false;
  }
  *corners = refined;
  return true;
}

// The quadrilateral `corners` (any cyclic order) with each edge moved outwards by `grow_px`: libapriltag's quad of
// a tag found in an image whose white was grown by that much, back on the tag's edges. False (unchanged) for a
// degenerate quad.
bool GrowQuad(double grow_px, std::array<Eigen::Vector2d, 4>* corners) {
  const Eigen::Vector2d centre = 0.25 * ((*corners)[0] + (*corners)[1] + (*corners)[2] + (*corners)[3]);
  std::array<Eigen::Vector3d, 4> lines;  // a u + b v + c = 0, (a, b) the outward unit normal
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2d a = (*corners)[e], b = (*corners)[(e + 1) % 4];
    if ((b - a).norm() < 1e-9) return false;
    Eigen::Vector2d normal = Eigen::Vector2d(a.y() - b.y(), b.x() - a.x()).normalized();
    if (normal.dot(0.5 * (a + b) - centre) < 0) normal = -normal;
    lines[e] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(a) - grow_px);
  }
  std::array<Eigen::Vector2d, 4> grown;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d point = lines[(k + 3) % 4].cross(lines[k]);
    if (std::abs(point.z()) < 1e-12) return false;
    grown[k] = point.head<2>() / point.z();
  }
  *corners = grown;
  return true;
}

// A Kalibr AprilGrid's tag corners are saddle points (the tag and a corner square meet there, black on one
// diagonal, white on the other): cv::cornerSubPix in a window of half kSaddleWindowBits tag bits, which stays
// inside the tag's 2-bit border and the corner square (3 bits at Kalibr's usual spacing 0.3).
constexpr double kSaddleWindowBits = 1.5;
constexpr int kSaddleMinHalfWindowPx = 2, kSaddleMaxHalfWindowPx = 10;  // Kalibr's own window: half 2 px
constexpr int kSaddleIterations = 40;
constexpr double kSaddleEpsilonPx = 1e-3;

void RefineSaddles(const GreyImage& image, int bits_across, std::array<Eigen::Vector2d, 4>* corners) {
  double edge_px = 0;
  for (int k = 0; k < 4; ++k) edge_px += 0.25 * ((*corners)[(k + 1) % 4] - (*corners)[k]).norm();
  const int half = std::clamp(static_cast<int>(kSaddleWindowBits * edge_px / bits_across), kSaddleMinHalfWindowPx,
                              kSaddleMaxHalfWindowPx);
  const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
  std::vector<cv::Point2f> points;
  for (const Eigen::Vector2d& c : *corners) points.emplace_back(c.x(), c.y());
  cv::cornerSubPix(grey, points, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, kSaddleIterations,
                                    kSaddleEpsilonPx));
  for (int k = 0; k < 4; ++k) (*corners)[k] = Eigen::Vector2d(points[k].x, points[k].y);
}

// ChArUco corners need this many neighbouring markers found (interpolateCornersCharuco's minMarkers: 2 = both
// markers diagonal to the corner, the local homography then predicts it well).
constexpr int kCharucoMinMarkers = 2;
constexpr double kHalfPixel = 0.5;
// A Kalibr AprilGrid's tags are searched in the image with white grown by a maximum over this window (pixels): one
// pixel to the right and down parts the corner squares from the tag corners they touch, and keeps the data bits of
// tags 3 px per bit small (a 3 x 3 window loses them). The quads found are then grown back by half a pixel on
// every edge (the average) before the corners are refined on the image itself.
constexpr int kAprilGridGrowWindow = 2;
constexpr double kAprilGridGrowPx = 0.5;

// A ChArUco board: its ArUco markers (in the inverted image for an inverted print), then its inner corners from
// each corner's neighbouring markers (OpenCV's local homography, then cornerSubPix in a window sized to the
// distance to the markers' corners, so that it never reaches a marker). Any corners with known ids count (partial
// views); corners closer to the image border than options.border_margin_px are dropped.
TargetObservation DetectCharuco(const CalibrationTarget& target, const GreyImage& image,
                                const DetectionOptions& options) {
  TargetObservation observation;
  cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
  constexpr uint8_t kWhite = 255;
  if (target.inverted) grey = kWhite - grey;
  const cv::Ptr<cv::aruco::CharucoBoard> board = MakeCharucoBoard(target);
  std::vector<std::vector<cv::Point2f>> all_markers, markers;
  std::vector<int> all_ids, ids;
  {
    // One OpenCV thread while the markers are searched: detectMarkers searches its threshold scales in parallel and
    // keeps the first of two candidates too close together, so that with several threads the contour kept (and the
    // corners interpolated from it) depended on the threads' timing — two runs calibrated differently.
    const int threads = cv::getNumThreads();
    cv::setNumThreads(1);
    cv::aruco::detectMarkers(grey, board->dictionary, all_markers, all_ids);
    cv::setNumThreads(threads);
  }
  std::map<int, int> copies;
  for (int id : all_ids) ++copies[id];
  // In id order: detectMarkers' order depends on its threads' timing, and the solve's sums on the order.
  std::map<int, size_t> by_id;
  for (size_t i = 0; i < all_ids.size(); ++i) {
    if (all_ids[i] >= target.num_markers()) {
      ++observation.tags_other_ids;
    } else if (copies[all_ids[i]] > 1) {
      ++observation.tags_rejected_duplicate;
    } else {
      by_id[all_ids[i]] = i;
    }
  }
  for (const auto& [id, i] : by_id) {
    markers.push_back(all_markers[i]);
    ids.push_back(id);
  }
  observation.tags_accepted = static_cast<int>(ids.size());
  if (ids.empty()) return observation;
  std::vector<cv::Point2f> corners;
  std::vector<int> corner_ids;
  cv::aruco::interpolateCornersCharuco(markers, ids, grey, board, corners, corner_ids, cv::noArray(), cv::noArray(),
                                       kCharucoMinMarkers);
  if (corners.empty()) return observation;
  const double low = options.border_margin_px;
  const double high_u = image.width - 1 - low, high_v = image.height - 1 - low;
  std::vector<size_t> order(corners.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return corner_ids[a] < corner_ids[b]; });
  for (const size_t i : order) {
    // OpenCV 4.6's interpolateCornersCharuco puts the top-left pixel's corner at (0, 0) (opencv_contrib pull
    // request 3024): half a pixel more than this project's pixel-centre convention.
    const cv::Point2d c(corners[i].x - kHalfPixel, corners[i].y - kHalfPixel);
    if (c.x < low || c.y < low || c.x > high_u || c.y > high_v) continue;
    observation.point_ids.push_back(corner_ids[i]);
    observation.pixels.emplace_back(c.x, c.y);
  }
  return observation;
}

}  // namespace

TargetObservation DetectTarget(const CalibrationTarget& target, const ColorImage& image,
                               const DetectionOptions& options, AprilTagDetector* detector) {
  GreyImage grey;
  grey.width = image.width;
  grey.height = image.height;
  grey.data = ToGrey(image);
  return DetectTarget(target, grey, options, detector);
}

TargetObservation DetectTarget(const CalibrationTarget& target, const GreyImage& image,
                               const DetectionOptions& options, AprilTagDetector* detector) {
  options.Check();
  TargetObservation observation;
  if (target.type == CalibrationTarget::Type::kCharuco) return DetectCharuco(target, image, options);

  if (target.type == CalibrationTarget::Type::kChessboard) {
    const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
    std::vector<cv::Point2f> corners;
    const cv::Size pattern(target.cols, target.rows);
    if (!cv::findChessboardCorners(mat, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      return observation;
    }
    // A board with a row or column more than the target declares is also found as the declared sub-pattern: look.
    std::vector<cv::Point2f> larger;
    for (const cv::Size bigger : {cv::Size(target.cols + 1, target.rows), cv::Size(target.cols, target.rows + 1)}) {
      if (observation.larger_rows == 0 && cv::findChessboardCorners(mat, bigger, larger, cv::CALIB_CB_ADAPTIVE_THRESH |
                                                                     cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK)) {
        observation.larger_rows = bigger.height;
        observation.larger_cols = bigger.width;
      }
    }
    cv::cornerSubPix(mat, corners, cv::Size(options.subpix_window, options.subpix_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.1));
    for (size_t i = 0; i < corners.size(); ++i) {
      observation.point_ids.push_back(static_cast<int>(i));
      observation.pixels.emplace_back(corners[i].x, corners[i].y);
    }
    return observation;
  }
  P4D_CHECK(detector != nullptr, "an AprilTag target needs a detector");
  const double low = options.border_margin_px;
  const double high_u = image.width - 1 - options.border_margin_px, high_v = image.height - 1 - options.border_margin_px;
  const uint8_t* pixels = image.data.data();
  cv::Mat grown;
  if (target.type == CalibrationTarget::Type::kAprilGrid) {
    const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(pixels));
    cv::dilate(grey, grown, cv::Mat::ones(kAprilGridGrowWindow, kAprilGridGrowWindow, CV_8U));
    pixels = grown.data;
  }
  const std::vector<TagDetection> tags = detector->Detect(pixels, image.width, image.height);
  const int bits_across = detector->bits_across();
  std::vector<int> copies(target.num_tags(), 0);
  for (const TagDetection& tag : tags) {
    const int index = tag.id - target.first_id;
    if (index >= 0 && index < target.num_tags()) ++copies[index];
  }
  for (const TagDetection& tag : tags) {
    const int index = tag.id - target.first_id;
    if (index < 0 || index >= target.num_tags()) {
      ++observation.tags_other_ids;
      if (tag.hamming <= options.max_hamming && tag.decision_margin >= options.min_decision_margin) {
        TagDetection other = tag;
        if (options.refine_corners) RefineTagCorners(image, bits_across, &other.corners);
        observation.other_tags.push_back(other);
      }
      continue;
    }
    if (copies[index] > 1) {
      ++observation.tags_rejected_duplicate;
      continue;
    }
    if (tag.hamming > options.max_hamming) {
      ++observation.tags_rejected_hamming;
      continue;
    }
    if (tag.decision_margin < options.min_decision_margin) {
      ++observation.tags_rejected_margin;
      continue;
    }
    bool inside = true;
    for (const Eigen::Vector2d& c : tag.corners) {
      inside = inside && c.x() >= low && c.y() >= low && c.x() <= high_u && c.y() <= high_v;
    }
    if (!inside) {
      ++observation.tags_rejected_border;
      continue;
    }
    ++observation.tags_accepted;
    std::array<Eigen::Vector2d, 4> corners = tag.corners;
    if (target.type == CalibrationTarget::Type::kAprilGrid) GrowQuad(kAprilGridGrowPx, &corners);
    if (options.refine_corners) observation.tags_refined += RefineTagCorners(image, bits_across, &corners) ? 1 : 0;
    if (target.type == CalibrationTarget::Type::kAprilGrid) RefineSaddles(image, bits_across, &corners);
    const std::array<int, 4> point_ids = target.TagPointIds(index);
    for (int k = 0; k < 4; ++k) {
      observation.point_ids.push_back(point_ids[k]);
      observation.pixels.push_back(corners[k]);
    }
  }
  return observation;
}

}  // namespace p4d
