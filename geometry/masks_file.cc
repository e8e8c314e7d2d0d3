#include "geometry/masks_file.h"

#include <set>

#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/yaml_fields.h"

namespace p4d {
namespace {

// Overlaps are written to this many significant digits.
constexpr int kOverlapPrecision = 3;

// Mask images are 8- or 16-bit: no value above this can be drawn.
constexpr int kMaxMaskValue = 65535;

std::string Line(const YAML::Node& node) { return "line " + std::to_string(node.Mark().line + 1); }

MaskValueInfo ReadValue(const std::string& path, const YAML::Node& node, size_t index) {
  const std::string where = "values[" + std::to_string(index) + "]";
  const Fields fields(path, where);
  if (!node.IsMap()) throw InputError(path, where + " (" + Line(node) + ")", "a map", Describe(node));
  MaskValueInfo info;
  info.value = fields.Get<int>(node, "value", "a mask value in [1, 65535]");
  if (info.value < 1 || info.value > kMaxMaskValue) {
    throw InputError(path, fields.Name("value") + " (" + Line(node) + ")",
                     "a mask value in [1, " + std::to_string(kMaxMaskValue) + "]", std::to_string(info.value));
  }
  const std::string label = fields.Get<std::string>(node, "label", "robot or object");
  if (label == MaskLabelName(MaskLabel::kRobot)) {
    info.label = MaskLabel::kRobot;
  } else if (label == MaskLabelName(MaskLabel::kObject)) {
    info.label = MaskLabel::kObject;
  } else {
    throw InputError(path, fields.Name("label") + " (" + Line(node["label"]) + ")", "robot or object",
                     "'" + label + "'");
  }
  if (node["body"]) info.body = fields.Get<std::string>(node, "body", "a body name");
  if (node["rigid"]) info.rigid = fields.Get<bool>(node, "rigid", "true or false");
  if (node["first_frame"]) info.first_frame = fields.Get<int>(node, "first_frame", "a frame index");
  if (node["pixels"]) info.pixels = fields.Get<int64_t>(node, "pixels", "a pixel count");
  if (node["rigid_overlap"]) info.rigid_overlap = fields.Get<double>(node, "rigid_overlap", "a fraction");
  return info;
}

}  // namespace

const char* MaskLabelName(MaskLabel label) { return label == MaskLabel::kRobot ? "robot" : "object"; }

const MaskValueInfo* MasksFile::Find(int value) const {
  for (const MaskValueInfo& info : values) {
    if (info.value == value) return &info;
  }
  return nullptr;
}

MasksFile ReadMasksFile(const std::string& path) {
  return ReadYaml(path, [&](const YAML::Node& root) -> MasksFile {
    const std::string expected_version = std::to_string(kMasksFormatVersion);
    if (!root.IsMap()) {
      throw InputError(path, "document", "a mapping with format_version and values", Describe(root));
    }
    const YAML::Node version = root.IsMap() ? root["format_version"] : YAML::Node();
    if (!version.IsDefined()) throw InputError(path, "format_version", expected_version, "nothing (field missing)");
    if (!version.IsScalar() || version.as<std::string>() != expected_version) {
      throw InputError(path, "format_version", expected_version, Describe(version));
    }
    const YAML::Node values = root["values"];
    if (!values.IsDefined() || !values.IsSequence()) {
      throw InputError(path, "values", "a list of {value, label, body, rigid}",
                       values.IsDefined() ? Describe(values) : "nothing (field missing)");
    }
    MasksFile masks;
    std::set<int> seen;
    for (size_t i = 0; i < values.size(); ++i) {
      MaskValueInfo info = ReadValue(path, values[i], i);
      if (!seen.insert(info.value).second) {
        throw InputError(path, "values[" + std::to_string(i) + "].value (" + Line(values[i]) + ")",
                         "each mask value listed once", std::to_string(info.value) + " again");
      }
      masks.values.push_back(std::move(info));
    }
    return masks;
  });
}

void WriteMasksFile(const MasksFile& masks, const std::string& path) {
  YAML::Emitter yaml;
  yaml.SetDoublePrecision(kOverlapPrecision);
  if (!masks.comment.empty()) yaml << YAML::Comment(masks.comment);
  yaml << YAML::BeginMap << YAML::Key << "format_version" << YAML::Value << kMasksFormatVersion << YAML::Key
       << "values" << YAML::Value << YAML::BeginSeq;
  for (const MaskValueInfo& v : masks.values) {
    P4D_CHECK(v.value >= 1, "mask values listed in masks.yaml are >= 1");
    yaml << YAML::Flow << YAML::BeginMap << YAML::Key << "value" << YAML::Value << v.value;
    if (!v.body.empty()) yaml << YAML::Key << "body" << YAML::Value << v.body;
    yaml << YAML::Key << "label" << YAML::Value << MaskLabelName(v.label);
    if (v.rigid) yaml << YAML::Key << "rigid" << YAML::Value << *v.rigid;
    if (v.first_frame) yaml << YAML::Key << "first_frame" << YAML::Value << *v.first_frame;
    if (v.pixels) yaml << YAML::Key << "pixels" << YAML::Value << *v.pixels;
    if (v.rigid_overlap) yaml << YAML::Key << "rigid_overlap" << YAML::Value << *v.rigid_overlap;
    yaml << YAML::EndMap;
  }
  yaml << YAML::EndSeq << YAML::EndMap;
  WriteFileAtomically(path, std::string(yaml.c_str()) + "\n");
}

}  // namespace p4d
