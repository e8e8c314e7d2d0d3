// masks.yaml: what each mask value of an episode means (docs/formats.md, "masks.yaml"). The one reader and writer
// of the file: rendered episodes (`p4d simulate render`) and `p4d segment` write it, the tracker reads it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace p4d {

constexpr int kMasksFormatVersion = 1;  // the format_version this code reads and writes

enum class MaskLabel : uint8_t { kRobot, kObject };
const char* MaskLabelName(MaskLabel label);  // "robot", "object"

struct MaskValueInfo {
  int value = 0;                         // the mask value, >= 1 (0 is the background and never listed)
  MaskLabel label = MaskLabel::kObject;  // robot (a known body) or object
  std::string body;                      // the model body the value shows (a MuJoCo body name); empty = not named
  // false: the value's pixels are not one rigid body (its points are tracked alone); absent = true.
  std::optional<bool> rigid;
  // Written by p4d segment: the frame index where the value first appears, its pixels over all cameras and frames,
  // and for instances the rigidity check's mean overlap.
  std::optional<int> first_frame;
  std::optional<int64_t> pixels;
  std::optional<double> rigid_overlap;

  bool is_rigid() const { return rigid.value_or(true); }
};

struct MasksFile {
  std::string comment;                 // a leading "# ..." line when written; empty = none
  std::vector<MaskValueInfo> values;   // ascending values, each once

  // The entry of mask value `value`, or null when the file does not list it (an object of unknown body).
  const MaskValueInfo* Find(int value) const;
};

// Reads masks.yaml. Throws InputError naming the file, the field and its line for a format_version other than
// kMasksFormatVersion (or none), a value list that is missing, a value below 1 or listed twice, or a label that is
// neither robot nor object. Keys it does not know are ignored.
MasksFile ReadMasksFile(const std::string& path);

// Writes masks.yaml atomically (temporary name, then rename): format_version, then each value as a one-line map
// {value, body, label, rigid, first_frame, pixels, rigid_overlap} with the fields that are set.
void WriteMasksFile(const MasksFile& masks, const std::string& path);

}  // namespace p4d
