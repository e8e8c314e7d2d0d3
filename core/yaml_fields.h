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

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string prefix_;
};

// Loads a YAML file; InputError for a missing file or a syntax error (with its line).
YAML::Node LoadYaml(const std::string& path);

}  // namespace p4d
