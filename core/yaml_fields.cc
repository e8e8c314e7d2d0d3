#include "core/yaml_fields.h"

#include <algorithm>
#include <filesystem>

#include "core/text_lines.h"

namespace p4d {
namespace fs = std::filesystem;

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined: return "nothing (field missing)";
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map: return "a mapping";
  }
  return "?";
}

void Fields::CheckKeys(const YAML::Node& map, const std::vector<std::string>& known) const {
  if (!map.IsMap()) return;
  for (const auto& item : map) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : Describe(item.first);
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    throw InputError(path_, Name(key), "a key of this format (closest: " + Closest(key, known) + ")",
                     "an unknown key");
  }
}

YAML::Node LoadYaml(const std::string& path) {
  if (!fs::is_regular_file(path)) throw InputError(path, "file", "an existing YAML file", "no such file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError(path, "YAML syntax", "valid YAML",
                     "an error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

void ThrowLayoutError(const std::string& path, const YAML::Exception& error, int line_offset) {
  throw InputError(path, error.mark.is_null() ? std::string("YAML") : "line " + std::to_string(error.mark.line + 1 + line_offset),
                   "the layout of its format (docs/formats.md)", error.msg);
}

}  // namespace p4d
