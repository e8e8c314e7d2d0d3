#include "calib/target.h"

#include <cmath>
#include <memory>
#include <set>

#include <apriltag/apriltag.h>
#include <opencv2/aruco/charuco.hpp>

#include "calib/apriltag_family.h"
#include "calib/charuco_board.h"
#include "geometry/camera.h"
#include "core/error.h"
#include "core/yaml_fields.h"

namespace p4d {

std::array<Eigen::Vector3d, 4> CalibrationTarget::TagCorners(int index) const {
  P4D_CHECK(type == Type::kAprilTagGrid && index >= 0 && index < num_tags(), "tag index out of range");
  const double pitch = tag_size_m + tag_spacing_m;
  const double x = (index % cols) * pitch, y = (index / cols) * pitch;
  return {Eigen::Vector3d(x, y, 0), Eigen::Vector3d(x + tag_size_m, y, 0),
          Eigen::Vector3d(x + tag_size_m, y + tag_size_m, 0), Eigen::Vector3d(x, y + tag_size_m, 0)};
}

std::array<int, 4> CalibrationTarget::TagPointIds(int index) const {
  P4D_CHECK(is_tag_grid() && index >= 0 && index < num_tags(), "tag index out of range");
  if (type == Type::kAprilTagGrid) return {4 * index + 3, 4 * index + 2, 4 * index + 1, 4 * index};
  // Kalibr's grid: 2 * cols points per row, tag (row, col) at grid row 2 * row and column 2 * col.
  const int grid_cols = 2 * cols;
  const int base = (index / cols) * 2 * grid_cols + (index % cols) * 2;
  return {base, base + 1, base + grid_cols + 1, base + grid_cols};
}

std::vector<Eigen::Vector3d> CalibrationTarget::Points() const {
  std::vector<Eigen::Vector3d> points;
  if (type == Type::kAprilGrid) {
    const double pitch = tag_size_m + tag_spacing_m;
    for (int r = 0; r < 2 * rows; ++r) {
      for (int c = 0; c < 2 * cols; ++c) {
        points.emplace_back((c / 2) * pitch + (c % 2) * tag_size_m, (r / 2) * pitch + (r % 2) * tag_size_m, 0);
      }
    }
  } else if (type == Type::kAprilTagGrid) {
    for (int i = 0; i < num_tags(); ++i) {
      for (const Eigen::Vector3d& corner : TagCorners(i)) points.push_back(corner);
    }
  } else if (type == Type::kChessboard) {
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) points.emplace_back(c * square_size_m, r * square_size_m, 0);
    }
  } else {
    // OpenCV's CharucoBoard::chessboardCorners: the inner corners from the board's top-left outer corner.
    for (int r = 1; r < rows; ++r) {
      for (int c = 1; c < cols; ++c) points.emplace_back(c * square_size_m, r * square_size_m, 0);
    }
  }
  return points;
}

Eigen::Vector2d CalibrationTarget::DrawnSize() const {
  if (is_tag_grid()) {
    // A Kalibr AprilGrid's corner squares reach one spacing beyond the outer tags.
    const double squares = type == Type::kAprilGrid ? 2 * tag_spacing_m : 0;
    return Eigen::Vector2d(cols * tag_size_m + (cols - 1) * tag_spacing_m + squares + 2 * margin_m,
                           rows * tag_size_m + (rows - 1) * tag_spacing_m + squares + 2 * margin_m);
  }
  if (type == Type::kCharuco) {
    return Eigen::Vector2d(cols * square_size_m + 2 * margin_m, rows * square_size_m + 2 * margin_m);
  }
  // A chessboard with rows x cols inner corners has (rows + 1) x (cols + 1) squares.
  return Eigen::Vector2d((cols + 1) * square_size_m + 2 * margin_m, (rows + 1) * square_size_m + 2 * margin_m);
}

namespace {

constexpr int kMaxGridSide = 100;  // rows and columns of a target at most (tags, squares or corners)

void CheckLength(const std::string& path, const std::string& field, double value, bool allow_zero) {
  if (!std::isfinite(value) || value < 0 || (!allow_zero && value == 0)) {
    throw InputError(path, field, allow_zero ? "a length >= 0 in metres" : "a positive length in metres",
                     std::to_string(value));
  }
  if (value > 1.0) {
    throw InputError(path, field, "metres (a calibration target is smaller than 1 m)",
                     std::to_string(value) + " — millimetres by mistake? write " + std::to_string(value / 1000));
  }
}

struct NamedDictionary {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
  int markers;
};

// OpenCV 4.6's predefined ArUco dictionaries and their sizes.
const NamedDictionary kArucoDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50},         {"DICT_4X4_100", cv::aruco::DICT_4X4_100, 100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, 250},      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, 50},         {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, 250},      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, 1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, 50},         {"DICT_6X6_100", cv::aruco::DICT_6X6_100, 100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250},      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, 1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, 50},         {"DICT_7X7_100", cv::aruco::DICT_7X7_100, 100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, 250},      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5, 30},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9, 35},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10, 2320},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11, 587}};

// The ChArUco fields of a target file (type: charuco) into *target; their names into *known.
void ReadCharucoFields(const std::string& path, const YAML::Node& root, const Fields& fields,
                       CalibrationTarget* target, std::set<std::string>* known) {
  target->type = CalibrationTarget::Type::kCharuco;
  target->square_size_m = fields.Get<double>(root, "square_size_m", "a length in metres");
  target->marker_size_m = fields.Get<double>(root, "marker_size_m", "a length in metres");
  target->dictionary = fields.Get<std::string>(root, "dictionary", "an ArUco dictionary name");
  if (root["legacy_pattern"]) target->legacy_pattern = fields.Get<bool>(root, "legacy_pattern", "true or false");
  if (root["inverted"]) target->inverted = fields.Get<bool>(root, "inverted", "true or false");
  CheckLength(path, "square_size_m", target->square_size_m, false);
  CheckLength(path, "marker_size_m", target->marker_size_m, false);
  if (target->marker_size_m >= target->square_size_m) {
    throw InputError(path, "marker_size_m", "less than square_size_m (" + std::to_string(target->square_size_m) + ")",
                     std::to_string(target->marker_size_m));
  }
  if (ArucoDictionaryId(target->dictionary) < 0) {
    throw InputError(path, "dictionary", ArucoDictionaryNames(), "'" + target->dictionary + "'");
  }
  known->insert({"square_size_m", "marker_size_m", "dictionary", "legacy_pattern", "inverted"});
}

// Checks of a ChArUco target that need its rows and cols.
void CheckCharucoLayout(const std::string& path, const CalibrationTarget& target) {
  int markers = 0;
  ArucoDictionaryId(target.dictionary, &markers);
  if (target.num_markers() > markers) {
    throw InputError(path, "dictionary", "one with at least the board's " + std::to_string(target.num_markers()) +
                     " markers", "'" + target.dictionary + "' with " + std::to_string(markers));
  }
  // OpenCV < 4.6 placed the markers differently on boards with an even number of rows; OpenCV 4.6 draws and
  // detects only the new layout.
  if (target.legacy_pattern && target.rows % 2 == 0) {
    throw InputError(path, "legacy_pattern", "false, or an odd number of rows (the legacy layout of an even-row "
                     "board is not supported by OpenCV 4.6)", "true with rows " + std::to_string(target.rows));
  }
}

// Kalibr's integer field `key` in [minimum, kMaxGridSide].
int KalibrCount(const std::string& path, const YAML::Node& root, const Fields& fields, const char* key,
                int minimum) {
  const int value = fields.Get<int>(root, key, "a positive integer");
  if (value < minimum || value > kMaxGridSide) {
    throw InputError(path, key, "an integer in [" + std::to_string(minimum) + ", " + std::to_string(kMaxGridSide) + "]",
                     std::to_string(value));
  }
  return value;
}

// A Kalibr target file as Kalibr reads it (target_type aprilgrid or checkerboard; docs/formats.md).
CalibrationTarget ReadKalibrTarget(const std::string& path, const YAML::Node& root, const Fields& fields) {
  CalibrationTarget target;
  const std::string type = fields.Get<std::string>(root, "target_type", "aprilgrid or checkerboard");
  std::set<std::string> known = {"target_type"};
  if (type == "aprilgrid") {
    target.type = CalibrationTarget::Type::kAprilGrid;
    target.rows = KalibrCount(path, root, fields, "tagRows", 1);
    target.cols = KalibrCount(path, root, fields, "tagCols", 1);
    target.tag_size_m = fields.Get<double>(root, "tagSize", "a length in metres");
    CheckLength(path, "tagSize", target.tag_size_m, false);
    const double spacing = fields.Get<double>(root, "tagSpacing", "the gap between tags as a fraction of tagSize");
    if (!(spacing > 0 && spacing <= 1)) {
      throw InputError(path, "tagSpacing", "a fraction of tagSize in (0, 1]", std::to_string(spacing));
    }
    target.tag_spacing_m = spacing * target.tag_size_m;
    target.margin_m = target.tag_spacing_m;  // drawing: white as wide as the gaps around the corner squares
    known.insert({"tagRows", "tagCols", "tagSize", "tagSpacing"});
  } else if (type == "checkerboard") {
    target.type = CalibrationTarget::Type::kChessboard;
    target.rows = KalibrCount(path, root, fields, "targetRows", 2);
    target.cols = KalibrCount(path, root, fields, "targetCols", 2);
    target.square_size_m = fields.Get<double>(root, "rowSpacingMeters", "a length in metres");
    CheckLength(path, "rowSpacingMeters", target.square_size_m, false);
    const double col_spacing_m = fields.Get<double>(root, "colSpacingMeters", "a length in metres");
    if (col_spacing_m != target.square_size_m) {
      throw InputError(path, "colSpacingMeters", "rowSpacingMeters (" + std::to_string(target.square_size_m) +
                       ": P4D's chessboards have square cells)", std::to_string(col_spacing_m));
    }
    target.margin_m = target.square_size_m;
    known.insert({"targetRows", "targetCols", "rowSpacingMeters", "colSpacingMeters"});
  } else {
    throw InputError(path, "target_type", "aprilgrid or checkerboard (Kalibr's target types P4D reads)",
                     "'" + type + "'");
  }
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (!known.count(key)) throw InputError(path, key, "a field of a Kalibr " + type + " target", "an unknown field");
  }
  return target;
}

}  // namespace

int ArucoDictionaryId(const std::string& name, int* markers) {
  for (const NamedDictionary& dictionary : kArucoDictionaries) {
    if (name == dictionary.name) {
      if (markers != nullptr) *markers = dictionary.markers;
      return dictionary.id;
    }
  }
  return -1;
}

std::string ArucoDictionaryNames() {
  std::string names;
  for (const NamedDictionary& dictionary : kArucoDictionaries) {
    names += (names.empty() ? "" : ", ") + std::string(dictionary.name);
  }
  return "one of " + names;
}

CalibrationTarget ReadTarget(const std::string& path) {
  return ReadYaml(path, [&](const YAML::Node& root) -> CalibrationTarget {
    const Fields fields(path, "");
    if (!root.IsMap()) throw InputError(path, "document", "a mapping", Describe(root));
    if (root["target_type"]) return ReadKalibrTarget(path, root, fields);
    const int version = fields.Get<int>(root, "format_version", "an integer");
    if (version != kTargetFormatVersion) throw InputError(path, "format_version", "1", std::to_string(version));
    CalibrationTarget target;
    const std::string type = fields.Get<std::string>(root, "type", "apriltag_grid, chessboard or charuco");
    std::set<std::string> known = {"format_version", "type", "rows", "cols", "margin_m"};
    if (type == "apriltag_grid") {
      target.type = CalibrationTarget::Type::kAprilTagGrid;
      target.tag_size_m = fields.Get<double>(root, "tag_size_m", "a length in metres");
      target.tag_spacing_m = fields.Get<double>(root, "tag_spacing_m", "a length in metres");
      if (root["family"]) target.family = fields.Get<std::string>(root, "family", "a tag family name");
      if (root["first_id"]) target.first_id = fields.Get<int>(root, "first_id", "an integer");
      CheckLength(path, "tag_size_m", target.tag_size_m, false);
      CheckLength(path, "tag_spacing_m", target.tag_spacing_m, true);
      if (target.tag_spacing_m == 0) {
        throw InputError(path, "tag_spacing_m", "white space between tags (> 0; libapriltag 3.3 cannot decode "
                         "Kalibr AprilGrids whose tags touch)", "0");
      }
      if (!IsSupportedTagFamily(target.family)) {
        throw InputError(path, "family", SupportedTagFamilies(), "'" + target.family + "'");
      }
      known.insert({"tag_size_m", "tag_spacing_m", "family", "first_id"});
    } else if (type == "chessboard") {
      target.type = CalibrationTarget::Type::kChessboard;
      target.square_size_m = fields.Get<double>(root, "square_size_m", "a length in metres");
      CheckLength(path, "square_size_m", target.square_size_m, false);
      known.insert("square_size_m");
    } else if (type == "charuco") {
      ReadCharucoFields(path, root, fields, &target, &known);
    } else {
      throw InputError(path, "type", "apriltag_grid, chessboard or charuco", "'" + type + "'");
    }
    target.rows = fields.Get<int>(root, "rows", "a positive integer");
    target.cols = fields.Get<int>(root, "cols", "a positive integer");
    const int minimum = target.type == CalibrationTarget::Type::kAprilTagGrid ? 1 : 2;
    if (target.rows < minimum || target.rows > kMaxGridSide) {
      throw InputError(path, "rows", "an integer in [" + std::to_string(minimum) + ", 100]", std::to_string(target.rows));
    }
    if (target.cols < minimum || target.cols > kMaxGridSide) {
      throw InputError(path, "cols", "an integer in [" + std::to_string(minimum) + ", 100]", std::to_string(target.cols));
    }
    if (root["margin_m"]) target.margin_m = fields.Get<double>(root, "margin_m", "a length in metres");
    CheckLength(path, "margin_m", target.margin_m, true);
    for (const auto& entry : root) {
      const std::string key = entry.first.as<std::string>();
      if (!known.count(key)) throw InputError(path, key, "a field of a " + type + " target", "an unknown field");
    }
    if (target.type == CalibrationTarget::Type::kCharuco) CheckCharucoLayout(path, target);
    if (target.type == CalibrationTarget::Type::kAprilTagGrid) {
      const int ids = TagFamilyCodes(target.family);
      if (target.first_id < 0 || target.first_id + target.num_tags() > ids) {
        throw InputError(path, "first_id", "ids first_id .. first_id + rows * cols - 1 within the family's " +
                         std::to_string(ids) + " codes", std::to_string(target.first_id));
      }
    }
    return target;
  });
}

namespace {

// Pixels spanned by `length_m` at `pixels_per_m`; InputError unless whole.
int WholePixels(double length_m, double pixels_per_m, const char* what) {
  const double pixels = length_m * pixels_per_m;
  const double rounded = std::round(pixels);
  if (std::abs(pixels - rounded) > 1e-6 * std::max(1.0, pixels)) {
    throw InputError(std::string("target drawing: ") + what + " is " + std::to_string(pixels) +
                     " pixels at " + std::to_string(pixels_per_m) + " pixels per metre (must be whole; choose "
                     "another --pixels-per-m)");
  }
  return static_cast<int>(rounded);
}

}  // namespace

cv::Ptr<cv::aruco::CharucoBoard> MakeCharucoBoard(const CalibrationTarget& target) {
  P4D_CHECK(target.type == CalibrationTarget::Type::kCharuco, "not a ChArUco target");
  const int id = ArucoDictionaryId(target.dictionary);
  P4D_CHECK(id >= 0, "unknown ArUco dictionary");
  return cv::aruco::CharucoBoard::create(
      target.cols, target.rows, static_cast<float>(target.square_size_m), static_cast<float>(target.marker_size_m),
      cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(id)));
}

namespace {

// A ChArUco board drawn by OpenCV at whole pixels per square and marker, inside `margin_px` of white (black when
// inverted).
ColorImage DrawCharuco(const CalibrationTarget& target, double pixels_per_m, int margin_px) {
  const int square = WholePixels(target.square_size_m, pixels_per_m, "square_size_m");
  const int marker = WholePixels(target.marker_size_m, pixels_per_m, "marker_size_m");
  if ((square - marker) % 2 != 0) {
    throw InputError("target drawing: square_size_m - marker_size_m is " + std::to_string(square - marker) +
                     " pixels, not even (the marker is centred in its square); choose another --pixels-per-m");
  }
  cv::Mat board;
  MakeCharucoBoard(target)->draw(cv::Size(target.cols * square, target.rows * square), board, 0, 1);
  ColorImage image;
  image.width = board.cols + 2 * margin_px;
  image.height = board.rows + 2 * margin_px;
  constexpr uint8_t kWhite = 255;
  image.rgb.assign(3 * static_cast<size_t>(image.width) * image.height, kWhite);
  for (int y = 0; y < board.rows; ++y) {
    for (int x = 0; x < board.cols; ++x) {
      uint8_t* p = &image.rgb[3 * (static_cast<size_t>(y + margin_px) * image.width + x + margin_px)];
      p[0] = p[1] = p[2] = board.at<uint8_t>(y, x);
    }
  }
  if (target.inverted) {
    for (uint8_t& value : image.rgb) value = kWhite - value;
  }
  return image;
}

// The w x h rectangle at (x0, y0) of *image set to grey `value`.
void FillGrey(int x0, int y0, int w, int h, uint8_t value, ColorImage* image) {
  for (int y = y0; y < y0 + h; ++y) {
    for (int x = x0; x < x0 + w; ++x) {
      uint8_t* p = &image->rgb[3 * (static_cast<size_t>(y) * image->width + x)];
      p[0] = p[1] = p[2] = value;
    }
  }
}

// A Kalibr AprilGrid (target.h): each tag libapriltag's drawing of its id with the outer white ring painted black
// (a border two bits wide), a black square of the spacing's size at every tag corner, tag 0 at the bottom left.
ColorImage DrawAprilGrid(const CalibrationTarget& target, double pixels_per_m, int margin_px) {
  const TagFamilyPtr family = CreateTagFamily(target.family);
  const int bits = family->total_width;  // the 2-bit border: the family's drawing with its white ring black
  const int tag = WholePixels(target.tag_size_m, pixels_per_m, "tagSize");
  if (tag % bits != 0) {
    throw InputError("target drawing: tagSize is " + std::to_string(tag) + " pixels, not a multiple of the " +
                     std::to_string(bits) + " bits across a Kalibr " + target.family + " tag; choose another "
                     "--pixels-per-m");
  }
  const int spacing = WholePixels(target.tag_spacing_m, pixels_per_m, "tagSpacing x tagSize");
  const int bit = tag / bits, pitch = tag + spacing, outside = margin_px + spacing;
  ColorImage image;
  image.width = target.cols * tag + (target.cols - 1) * spacing + 2 * outside;
  image.height = target.rows * tag + (target.rows - 1) * spacing + 2 * outside;
  constexpr uint8_t kWhite = 255, kBlack = 0;
  image.rgb.assign(3 * static_cast<size_t>(image.width) * image.height, kWhite);
  auto fill = [&](int x0, int y0, int w, int h, uint8_t value) { FillGrey(x0, y0, w, h, value, &image); };
  const int ring = (family->total_width - family->width_at_border) / 2;
  for (int i = 0; i < target.num_tags(); ++i) {
    const int x0 = outside + (i % target.cols) * pitch;
    const int y0 = outside + (target.rows - 1 - i / target.cols) * pitch;  // rows counted from the bottom
    image_u8_t* code = apriltag_to_image(family.get(), target.first_id + i);
    for (int by = 0; by < code->height; ++by) {
      for (int bx = 0; bx < code->width; ++bx) {
        const bool border = bx < ring || by < ring || bx >= code->width - ring || by >= code->height - ring;
        fill(x0 + bx * bit, y0 + by * bit, bit, bit, border ? kBlack : code->buf[by * code->stride + bx]);
      }
    }
    image_u8_destroy(code);
    for (const int dx : {-spacing, tag}) {
      for (const int dy : {-spacing, tag}) fill(x0 + dx, y0 + dy, spacing, spacing, kBlack);
    }
  }
  return image;
}

}  // namespace

ColorImage DrawTarget(const CalibrationTarget& target, double pixels_per_m) {
  if (!(pixels_per_m > 0)) throw InputError("DrawTarget.pixels_per_m = " + std::to_string(pixels_per_m) + " (must be > 0)");
  // The drawing's size is checked before anything is allocated.
  const Eigen::Vector2d drawn_px = target.DrawnSize() * pixels_per_m;
  if (!(drawn_px.maxCoeff() <= kMaxImageSidePx)) {
    throw InputError("target", "--pixels-per-m",
                     "a drawing of at most " + std::to_string(kMaxImageSidePx) + " px per side",
                     std::to_string(static_cast<int64_t>(drawn_px.x())) + "x" +
                         std::to_string(static_cast<int64_t>(drawn_px.y())) + " px at " + std::to_string(pixels_per_m) +
                         " px/m");
  }
  const int margin = WholePixels(target.margin_m, pixels_per_m, "margin_m");
  ColorImage image;
  auto fill = [&](int x0, int y0, int w, int h, uint8_t value) { FillGrey(x0, y0, w, h, value, &image); };
  if (target.type == CalibrationTarget::Type::kCharuco) return DrawCharuco(target, pixels_per_m, margin);
  if (target.type == CalibrationTarget::Type::kAprilGrid) return DrawAprilGrid(target, pixels_per_m, margin);
  if (target.type == CalibrationTarget::Type::kChessboard) {
    const int square = WholePixels(target.square_size_m, pixels_per_m, "square_size_m");
    image.width = (target.cols + 1) * square + 2 * margin;
    image.height = (target.rows + 1) * square + 2 * margin;
    image.rgb.assign(3 * static_cast<size_t>(image.width) * image.height, 255);
    for (int r = 0; r <= target.rows; ++r) {
      for (int c = 0; c <= target.cols; ++c) {
        if ((r + c) % 2 == 0) fill(margin + c * square, margin + r * square, square, square, 0);
      }
    }
    return image;
  }
  const TagFamilyPtr family = CreateTagFamily(target.family);
  const int bits = family->width_at_border;
  const int tag = WholePixels(target.tag_size_m, pixels_per_m, "tag_size_m");
  if (tag % bits != 0) {
    throw InputError("target drawing: tag_size_m is " + std::to_string(tag) + " pixels, not a multiple of the " +
                     std::to_string(bits) + " bits across a " + target.family + " tag; choose another --pixels-per-m");
  }
  const int spacing = WholePixels(target.tag_spacing_m, pixels_per_m, "tag_spacing_m");
  const int bit = tag / bits;
  image.width = target.cols * tag + (target.cols - 1) * spacing + 2 * margin;
  image.height = target.rows * tag + (target.rows - 1) * spacing + 2 * margin;
  image.rgb.assign(3 * static_cast<size_t>(image.width) * image.height, 255);
  const int offset = (family->total_width - family->width_at_border) / 2;  // white (or data) bits outside the border
  for (int i = 0; i < target.num_tags(); ++i) {
    image_u8_t* code = apriltag_to_image(family.get(), target.first_id + i);
    const int x0 = margin + (i % target.cols) * (tag + spacing) - offset * bit;
    const int y0 = margin + (i / target.cols) * (tag + spacing) - offset * bit;
    for (int by = 0; by < code->height; ++by) {
      for (int bx = 0; bx < code->width; ++bx) {
        const int x = x0 + bx * bit, y = y0 + by * bit;
        if (x < 0 || y < 0 || x + bit > image.width || y + bit > image.height) {
          if (code->buf[by * code->stride + bx] == 255) continue;  // white bits may fall off the drawing
          throw InputError("target drawing: margin_m is too small for the " + target.family +
                           " bits outside the tags' borders");
        }
        fill(x, y, bit, bit, code->buf[by * code->stride + bx]);
      }
    }
    image_u8_destroy(code);
  }
  return image;
}

}  // namespace p4d
