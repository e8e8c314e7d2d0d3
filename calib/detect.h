// Finding a calibration target in an image: AprilTag grids through libapriltag, chessboards and ChArUco boards
// through OpenCV (ChArUco: markers by the aruco module, in the inverted image for an inverted print; its inner
// corners interpolated from the markers around them and refined to sub-pixel; the markers are counted as tags).
//
// Pixel coordinates are the project's (OpenCV's: the centre of the top-left pixel is (0, 0)); libapriltag's own
// coordinates put pixel centres at +0.5 and are converted. Detections that cannot be trusted are rejected and
// counted, not silently dropped: tags decoded with more bit errors than allowed, with a low decision margin, or
// with a corner closer to the image border than a margin (a tag cut by the border has a wrong corner).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/target.h"
#include "core/options.h"
#include "geometry/image.h"

namespace p4d {

struct DetectionOptions {
  // AprilTag
  double quad_decimate = 1.0;  // 1 for calibration (libapriltag 3.3 biases corners otherwise)
  double quad_sigma = 0.0;
  bool refine_edges = true;
  int max_hamming = 0;
  double min_decision_margin = 20;
  double border_margin_px = 3;
  int threads = 1;
  // Re-fit each tag's four outer edges to the sub-pixel crossings of the black-white transition along the edge
  // normals and intersect them (libapriltag 3.3's corners are off by up to ~0.2 px even on ideal images).
  bool refine_corners = true;
  // Chessboard
  int subpix_window = 5;

  // The fields with their meaning, unit and range (core/options.h): Check(), the CLI flags and the JSON report.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"quad_decimate", &quad_decimate, "libapriltag decimation, [1, 4] (1 for calibration)",
                        Between(1, 4)});
    visit(Field<double>{"quad_sigma", &quad_sigma, "libapriltag Gaussian blur before quad detection, pixels, [0, 5]",
                        Between(0, 5)});
    visit(Field<bool>{"refine_edges", &refine_edges,
                      "libapriltag's edge refinement of the quad; --no- keeps its unrefined quads"});
    visit(Field<int>{"max_hamming", &max_hamming, "Bit errors accepted per tag, [0, 3]", Between(0, 3)});
    visit(Field<double>{"min_decision_margin", &min_decision_margin,
                        "Tags decoded below this margin are rejected, >= 0", AtLeast(0)});
    visit(Field<double>{"border_margin_px", &border_margin_px,
                        "Tags with a corner closer than this to the image border are rejected, pixels, >= 0",
                        AtLeast(0)});
    visit(Field<int>{"threads", &threads, "libapriltag threads, [1, 64]", Between(1, 64)});
    visit(Field<bool>{"refine_corners", &refine_corners,
                      "Re-fit each tag's edges to the sub-pixel black-white transition; --no- keeps libapriltag's "
                      "corners"});
    visit(Field<int>{"subpix_window", &subpix_window, "Chessboard cornerSubPix half window, pixels, [1, 30]",
                     Between(1, 30)});
  }
  // Throws InputError "DetectionOptions.<field> = <value> (<rule>)" for a value out of range.
  void Check() const;
};

// One tag as libapriltag reports it (corners converted to the project's pixel convention, libapriltag's order
// p[0..3] = bottom-left, bottom-right, top-right, top-left of the upright tag).
struct TagDetection {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners;
  int hamming = 0;
  double decision_margin = 0;
};

// A target seen in one image: the target points found (indices into CalibrationTarget::Points()) and their pixels.
struct TargetObservation {
  std::vector<int> point_ids;
  std::vector<Eigen::Vector2d> pixels;
  int tags_accepted = 0;
  int tags_refined = 0;  // accepted tags whose corners the edge refinement moved (DetectionOptions.refine_corners)
  int tags_rejected_hamming = 0;
  int tags_rejected_margin = 0;
  int tags_rejected_border = 0;
  int tags_other_ids = 0;  // decoded tags whose ids are not on the target
  std::vector<TagDetection> other_tags;  // those tags (e.g. a world tag fixed on the table), corners refined too
  int tags_rejected_duplicate = 0;  // ids decoded more than once in the image (all copies are rejected)
  // Chessboards: the image shows a board with more inner corners (larger_rows x larger_cols) than the target
  // declares: its corners would be matched to the wrong board points. 0 when not.
  int larger_rows = 0, larger_cols = 0;
  bool empty() const { return point_ids.empty(); }
};

// RAII wrapper around one libapriltag detector and its family (tag36h11 takes ~40 MB, tagStandard41h12 ~170 MB:
// create one per thread and reuse it).
class AprilTagDetector {
 public:
  // border_bits: the tags' black border, bits wide (2 for a Kalibr AprilGrid; CalibrationTarget::tag_border_bits).
  AprilTagDetector(const std::string& family, const DetectionOptions& options, int border_bits = 1);
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;
  // All tags of the family in an 8-bit grey image (row-major, width * height), before any rejection.
  std::vector<TagDetection> Detect(const uint8_t* grey, int width, int height);
  // Bits across a tag's black border square (8 for tag36h11): the scale of the data bits inside it.
  int bits_across() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Finds the target in a colour image. For tag grids `detector` must be a detector of the target's family and
// border. A Kalibr AprilGrid's corner squares touch its tags, which libapriltag's quad search cannot separate: its
// tags are found in the image with white grown by one pixel (a 2 x 2 maximum), their corners then refined on the
// image itself: edges, then the saddle point where each tag corner meets a corner square (cv::cornerSubPix).
TargetObservation DetectTarget(const CalibrationTarget& target, const GreyImage& image,
                               const DetectionOptions& options, AprilTagDetector* detector);
TargetObservation DetectTarget(const CalibrationTarget& target, const ColorImage& image,
                               const DetectionOptions& options, AprilTagDetector* detector);

// Grey conversion shared by the detectors (ITU-R 601 luma, as OpenCV's COLOR_RGB2GRAY).
std::vector<uint8_t> ToGrey(const ColorImage& image);

}  // namespace p4d
