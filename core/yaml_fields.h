// Typed access to YAML fields with InputError messages that name the file and the field, for every P4D file
// format written in YAML (rig files, motion scripts, targets). Internal helper: included by .cc files only.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/error.h"

namespace p4d {

// "nothing (field missing)", "'abc'", "a list of 3", "a mapping": how a found value is described in errors.
std::string Describe(const YAML::Node& node);

// Typed access to a YAML field with InputError messages naming file and field.
class Fields {
 public:
  Fields(std::string path, std::string prefix) : path_(std::move(path)), prefix_(std::move(prefix)) {}

  std::string Name(const std::string& field) const { return prefix_.empty() ? field : prefix_ + "." + field; }

  YAML::Node Require(const YAML::Node& map, const std::string& field) const {
    if (map.IsScalar() || map.IsSequence()) {
      throw InputError(path_, prefix_.empty() ? "document" : prefix_, "a mapping with '" + field + "'", Describe(map));
    }
    YAML::Node node = map[field];
    if (!node.IsDefined()) throw InputError(path_, Name(field), "a value", "nothing (field missing)");
    return node;
  }

  template <typename T>
  T Get(const YAML::Node& map, const std::string& field, const char* expected) const {
    return As<T>(Require(map, field), field, expected);
  }

  template <typename T>
  T As(const YAML::Node& node, const std::string& field, const char* expected) const {
    if (!node.IsScalar()) throw InputError(path_, Name(field), expected, Describe(node));
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(path_, Name(field), expected, Describe(node));
    }
  }

  std::vector<double> Numbers(const YAML::Node& node, const std::string& field, size_t count) const {
    const std::string expected = "a list of " + std::to_string(count) + " numbers";
    if (!node.IsSequence() || node.size() != count) throw InputError(path_, Name(field), expected, Describe(node));
    std::vector<double> values;
    for (size_t i = 0; i < count; ++i) {
      values.push_back(As<double>(node[i], field + "[" + std::to_string(i) + "]", "a number"));
    }
    return values;
  }

  // Every key of the mapping `map` is one of `known`: InputError naming the first other key and the closest known
  // one otherwise (a misspelt key would be ignored and its value never applied).
  void CheckKeys(const YAML::Node& map, const std::vector<std::string>& known) const;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string prefix_;
};

// Loads a YAML file; InputError for a missing file or a syntax error (with its line).
YAML::Node LoadYaml(const std::string& path);

// The InputError of a yaml-cpp exception while reading a file's nodes: "PATH: line N: expected the layout of its
// format (docs/formats.md), found MESSAGE"; `line_offset` lines precede the parsed text in the file.
[[noreturn]] void ThrowLayoutError(const std::string& path, const YAML::Exception& error, int line_offset);

// Loads a YAML file and returns read(root). A yaml-cpp exception that escapes `read` (a node of an unexpected
// kind: a subscript of a scalar, a key that is no string) becomes an InputError naming the file and line.
template <typename Read>
auto ReadYaml(const std::string& path, Read&& read) -> decltype(read(YAML::Node())) {
  const YAML::Node root = LoadYaml(path);
  try {
    return read(root);
  } catch (const YAML::Exception& e) {
    ThrowLayoutError(path, e, 0);
  }
}

}  // namespace p4d
