// Finding the calibration target in every image of a rig's cameras (`p4d calibrate`): a camera's images keyed by
// frame number, the target's points in each (optionally with Gaussian noise added, for accuracy studies), the
// camera's detection counts for the report, its image with the most target points (the background of the
// residual picture), and the corners of a world tag fixed in the scene (LocateWorldTag).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/calibrate.h"
#include "calib/detect.h"
#include "calib/target.h"
#include "core/options.h"
#include "core/progress.h"
#include "core/random.h"
#include "geometry/image.h"

namespace p4d {

struct EpisodeDetectionOptions {
  DetectionOptions detection;  // its own fields: AddOptionFlags / OptionsJson take it separately
  double corner_noise_px = 0;
  uint64_t noise_seed = 0;  // one noise sequence over all cameras, in the order detected
  int world_tag_id = -1;    // a tag fixed in the scene (not on the target) whose corners are collected
  // A view is used only when the target's points moved at least this much (median over the points seen in both,
  // pixels) since the camera's last view used; 0 = every view (a board held still in a video gives one view).
  double min_board_motion_px = 0;

  // The fields beyond `detection` with their meaning, unit and range (core/options.h): Check(), the CLI flags and
  // the JSON report.
  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<double>{"corner_noise_px", &corner_noise_px,
                        "Add Gaussian noise of this std. dev. to every detected corner (accuracy studies), pixels, "
                        ">= 0",
                        AtLeast(0, "0 = off")});
    visit(Field<uint64_t>{"noise_seed", &noise_seed, "Seed of --corner-noise-px"});
    visit(Field<int>{"world_tag_id", &world_tag_id,
                     "--world tag: id of a tag fixed in the scene (same family, not on the target); -1 = none",
                     AtLeast(-1, "-1 = none")});
    visit(Field<double>{"min_board_motion_px", &min_board_motion_px,
                        "Use a view only when the target moved at least this much since the camera's last view used "
                        "(median over the points seen in both), pixels, >= 0 (bounds the run on videos)",
                        AtLeast(0, "0 = every view")});
  }
  // Checks `detection`, then throws InputError "EpisodeDetectionOptions.<field> = <value> (<rule>)" for a value out
  // of range.
  void Check() const;
};

// One camera's detection counts over its images: the sums of TargetObservation's tag counts.
struct CameraDetectionCounts {
  int64_t images = 0;
  int images_with_target = 0;
  int tags_accepted = 0;
  int tags_refined = 0;
  int tags_rejected_hamming = 0;
  int tags_rejected_margin = 0;
  int tags_rejected_border = 0;
  int tags_rejected_duplicate = 0;
  int tags_other_ids = 0;
  int views_still = 0;  // views with the target not used: it had not moved min_board_motion_px since the last used
};

struct CameraDetections {
  CalibrationCameraInput camera;  // name, image size and one view per image (known_intrinsics left unset)
  CameraDetectionCounts counts;
  std::optional<GreyImage> best_image;  // the image with the most target points; none when no image shows any
  std::vector<std::array<Eigen::Vector2d, 4>> world_tag_corners;  // per image showing the world tag, in order
};

// The image files (.png, .jpg, .jpeg) of a folder keyed by frame number: the trailing digits of the file stem
// (000012.png, left12.jpg), as in episodes. InputError for a missing folder, a name without a frame number, two
// images of one frame, or no images.
std::map<int64_t, std::string> ListFrameImages(const std::string& folder);

// Finds the target in the images of one camera after another, with one AprilTag detector (built once: tag
// families take tens of MB) and one noise sequence.
class EpisodeDetector {
 public:
  EpisodeDetector(const CalibrationTarget& target, const EpisodeDetectionOptions& options);
  ~EpisodeDetector();
  EpisodeDetector(const EpisodeDetector&) = delete;
  EpisodeDetector& operator=(const EpisodeDetector&) = delete;

  // The target in every image of camera `name` (`images` as ListFrameImages gives them), in frame order; one
  // progress phase "detect <name>". InputError for an unreadable image or one whose size differs from the
  // camera's first image.
  CameraDetections Detect(const std::string& name, const std::map<int64_t, std::string>& images,
                          Progress* progress);
  // The same for a video (any container and codec OpenCV's FFmpeg backend reads), read one frame at a time:
  // frame i of the video is frame number frame_numbers[i], or skipped when that is negative. InputError for a
  // video that cannot be opened or whose frame count differs from frame_numbers.size().
  CameraDetections DetectVideo(const std::string& name, const std::string& video,
                               const std::vector<int64_t>& frame_numbers, Progress* progress);
  // The same with frame i of the video as frame number i, every frame_step-th frame used (>= 1).
  CameraDetections DetectVideoEvery(const std::string& name, const std::string& video, int frame_step,
                                    Progress* progress);

 private:
  CameraDetections DetectVideoFrames(const std::string& name, const std::string& video,
                                     const std::vector<int64_t>* frame_numbers, int frame_step, Progress* progress);
  struct Tally;
  // Detects the target in one image of a camera (`source` names it in messages) and adds the view to *found.
  void AddView(const std::string& source, int64_t frame, GreyImage image, Tally* tally, CameraDetections* found);
  // InputError when most views contradict the target file (a larger chessboard, another AprilTag grid layout).
  void CheckTally(const Tally& tally) const;

  CalibrationTarget target_;
  EpisodeDetectionOptions options_;
  std::unique_ptr<AprilTagDetector> detector_;  // for AprilTag grids only
  Random noise_;
};

}  // namespace p4d
