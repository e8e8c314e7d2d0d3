// Calibration targets: an AprilTag grid board, an OpenCV chessboard or an OpenCV ChArUco board, their target file,
// their points in the board frame, and their drawing (to print, or as a simulation texture).
//
// Board frame (metres): origin at the top-left corner of the first tag's black square (AprilTag grid), at the
// first inner corner (chessboard) or at the board's top-left outer corner (ChArUco, as OpenCV's CharucoBoard);
// x along the columns, y down the rows as the board is drawn, z = x × y into the board (OpenCV's convention for
// calibration targets). The board surface is z = 0.
//
// ChArUco boards follow OpenCV >= 4.6's layout (the top-left square black, markers in the white squares, ids row
// by row from 0); their points are the inner chessboard corners, row-major, OpenCV's charuco ids.
//
// AprilTag grids have white spacing between tags. Tag ids run row by row from first_id.
//
// Kalibr AprilGrids (Kalibr's own target file, `target_type: aprilgrid`) keep Kalibr's geometry exactly: tag36h11
// tags with a black border two bits wide (10 bits across the black square; the data bits are libapriltag's), a
// black square of the spacing's size at every tag corner, tag ids row by row from the bottom-left tag as printed;
// board frame origin at tag 0's bottom-left corner, x along the columns, y UP the rows as printed, z = x × y out of
// the printed face; points (tagRows * 2) x (tagCols * 2) in Kalibr's order: row r from the bottom, column c from the
// left, at ((c / 2) * (1 + tagSpacing) + c % 2, (r / 2) * (1 + tagSpacing) + r % 2) * tagSize.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/image.h"

namespace p4d {

inline constexpr int kTargetFormatVersion = 1;

struct CalibrationTarget {
  enum class Type { kAprilTagGrid, kChessboard, kCharuco, kAprilGrid };
  Type type = Type::kAprilTagGrid;
  int rows = 0;               // tag grids: tag rows; chessboard: inner corners per column; ChArUco: square rows
  int cols = 0;               // tag grids: tag columns; chessboard: inner corners per row; ChArUco: square columns
  double tag_size_m = 0;      // tag grids: edge of a tag's black square, metres (Kalibr's tagSize)
  double tag_spacing_m = 0;   // tag grids: gap between neighbouring tags' black squares, metres (Kalibr: tagSpacing
                              // x tagSize)
  std::string family = "tag36h11";  // AprilTag grid: libapriltag family name
  int first_id = 0;           // AprilTag grid: id of the top-left tag
  double square_size_m = 0;   // chessboard, ChArUco: edge of a square, metres
  double marker_size_m = 0;   // ChArUco: edge of an ArUco marker (inside a white square), metres, < square_size_m
  std::string dictionary = "DICT_4X4_50";  // ChArUco: OpenCV's predefined ArUco dictionary, by name
  bool legacy_pattern = false;  // ChArUco: OpenCV < 4.6's layout (differs from >= 4.6 only for even row counts)
  bool inverted = false;        // ChArUco: printed white on black (detected in the inverted image)
  double margin_m = 0;        // white border drawn around the pattern, metres (drawing only)

  bool is_tag_grid() const { return type == Type::kAprilTagGrid || type == Type::kAprilGrid; }
  int num_tags() const { return is_tag_grid() ? rows * cols : 0; }
  // Black border bits around a tag's data bits: 2 on a Kalibr AprilGrid, else the family's own (1).
  int tag_border_bits() const { return type == Type::kAprilGrid ? 2 : 1; }
  // AprilTag grid: board-frame corners of tag `index` (0-based, row-major), in the drawn image's order: top-left,
  // top-right, bottom-right, bottom-left.
  std::array<Eigen::Vector3d, 4> TagCorners(int index) const;
  // Tag grids: the indices into Points() of tag `index`'s corners in libapriltag's order (bottom-left,
  // bottom-right, top-right, top-left of the upright tag).
  std::array<int, 4> TagPointIds(int index) const;
  // ChArUco: markers on the board (one per white square).
  int num_markers() const { return type == Type::kCharuco ? rows * cols / 2 : 0; }
  // All target points in the board frame: 4 per tag (tag-major; AprilGrid: Kalibr's grid order, above) or the
  // (ChArUco) chessboard's inner corners (row-major).
  std::vector<Eigen::Vector3d> Points() const;
  // Width and height of the drawn board including margins, metres.
  Eigen::Vector2d DrawnSize() const;
};

// Reads a target file (YAML, docs/formats.md "Calibration target"): P4D's own, or Kalibr's as it is
// (`target_type: aprilgrid` or `checkerboard`). Throws InputError naming the file and the field; sizes that look
// like millimetres (tag_size_m > 1) are reported as such.
CalibrationTarget ReadTarget(const std::string& path);

// The OpenCV predefined ArUco dictionary (cv::aruco::PREDEFINED_DICTIONARY_NAME) of a name such as
// "DICT_4X4_1000"; -1 for an unknown name. Its number of markers in *markers when not null.
int ArucoDictionaryId(const std::string& name, int* markers = nullptr);
// The names ArucoDictionaryId knows, for messages.
std::string ArucoDictionaryNames();

// Draws the target as a grey image at `pixels_per_m`. Every tag edge, spacing and margin must be a whole number
// of pixels (and, for tags, of pixels per tag bit) so that the drawing is exact; otherwise InputError names the
// dimension. Tag bit patterns come from libapriltag (apriltag_to_image), ArUco markers from OpenCV
// (CharucoBoard::draw); an inverted ChArUco board is drawn inverted, margins included.
ColorImage DrawTarget(const CalibrationTarget& target, double pixels_per_m);

}  // namespace p4d
