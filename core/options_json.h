// Options structs as JSON, driven by their field lists (core/options.h): {field name: value}, enums as their
// choices' names — the "options" of the summaries and the resume fingerprints of the CLI and of p4d train.
// Header-only over nlohmann/json: a target that includes it links nlohmann_json::nlohmann_json.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/options.h"

namespace p4d {

namespace internal {

// Writes each field as {name: value}, enums as their choice's name; a name already in the object gets
// `clash_prefix` (with none, the field's value replaces it).
struct FieldJsonWriter {
  nlohmann::json* json;
  std::string clash_prefix;

  std::string Key(const char* name) const { return json->contains(name) ? clash_prefix + name : name; }
  template <typename T>
  void operator()(const Field<T>& field) const {
    (*json)[Key(field.name)] = *field.value;
  }
  template <typename E>
  void operator()(const EnumField<E>& field) const {
    (*json)[Key(field.name)] = ChoiceName(field.choices, *field.value);
  }
};

}  // namespace internal

// Adds every field of `options` to the JSON object *json (see FieldJsonWriter for a name already there).
template <typename Options>
void AddOptionsJson(const Options& options, nlohmann::json* json, const std::string& clash_prefix = "") {
  VisitFields(options, internal::FieldJsonWriter{json, clash_prefix});
}

// {field name: value} of every field.
template <typename Options>
nlohmann::json OptionsJson(const Options& options) {
  nlohmann::json json = nlohmann::json::object();
  AddOptionsJson(options, &json);
  return json;
}

}  // namespace p4d
