// Calibration targets: an AprilTag grid board or an OpenCV chessboard, their target file, their points in the
// board frame, and their drawing (to print, or as a simulation texture).
//
// Board frame (metres): origin at the top-left corner of the first tag's black square (AprilTag grid) or at
// the first inner corner (chessboard); x along the columns, y down the rows as the board is drawn, z = x × y
// into the board (OpenCV's convention for calibration targets). The board surface is z = 0.
//
// AprilTag grids have white spacing between tags (libapriltag 3.3 cannot decode Kalibr AprilGrids, whose black
// corner squares touch the tags). Tag ids run row by row from first_id.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/image.h"

namespace p4d {

inline constexpr int kTargetFormatVersion = 1;

struct CalibrationTarget {
  enum class Type { kAprilTagGrid, kChessboard };
  Type type = Type::kAprilTagGrid;
  int rows = 0;               // AprilTag grid: tag rows; chessboard: inner corners per column
  int cols = 0;               // AprilTag grid: tag columns; chessboard: inner corners per row
  double tag_size_m = 0;      // AprilTag grid: edge of a tag's black square, metres
  double tag_spacing_m = 0;   // AprilTag grid: white gap between neighbouring tags' black squares, metres
  std::string family = "tag36h11";  // AprilTag grid: libapriltag family name
  int first_id = 0;           // AprilTag grid: id of the top-left tag
  double square_size_m = 0;   // chessboard: edge of a square, metres
  double margin_m = 0;        // white border drawn around the pattern, metres (drawing only)

  int num_tags() const { return type == Type::kAprilTagGrid ? rows * cols : 0; }
  // Board-frame corners of tag `index` (0-based, row-major), in the drawn image's order: top-left, top-right,
  // bottom-right, bottom-left.
  std::array<Eigen::Vector3d, 4> TagCorners(int index) const;
  // All target points in the board frame: 4 per tag (tag-major) or the chessboard's inner corners (row-major).
  std::vector<Eigen::Vector3d> Points() const;
  // Width and height of the drawn board including margins, metres.
  Eigen::Vector2d DrawnSize() const;
};

// Reads a target file (YAML, docs/formats.md "Calibration target"). Throws InputError naming the file and the
// field; sizes that look like millimetres (tag_size_m > 1) are reported as such.
CalibrationTarget ReadTarget(const std::string& path);

// Draws the target as a grey image at `pixels_per_m`. Every tag edge, spacing and margin must be a whole number
// of pixels (and, for tags, of pixels per tag bit) so that the drawing is exact; otherwise InputError names the
// dimension. Tag bit patterns come from libapriltag (apriltag_to_image).
ColorImage DrawTarget(const CalibrationTarget& target, double pixels_per_m);

}  // namespace p4d
