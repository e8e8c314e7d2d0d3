// Command-line flags of options structs, driven by their field lists (core/options.h): the flag of field
// `num_points` is `--num-points` (with a prefix, `--segment-num-points`), a bool that defaults to true is
// `--no-<flag name>`, an enum takes its choices' names. Their JSON (keys the field names, enums their choices'
// names): core/options_json.h.
#pragma once

#include <map>
#include <string>
#include <type_traits>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/options.h"
#include "core/options_json.h"

namespace p4d::cli {

namespace internal {

inline std::string Dashed(const std::string& name) {
  std::string out = name;
  for (char& ch : out) {
    if (ch == '_') ch = '-';
  }
  return out;
}

struct FlagAdder {
  CLI::App* sub;
  std::string prefix;  // e.g. "segment-"

  template <typename T>
  void operator()(const Field<T>& field) const {
    const std::string flag = prefix + Dashed(field.name);
    if constexpr (std::is_same_v<T, bool>) {
      RegisterOptionFlag(field.value, (*field.value ? "--no-" : "--") + flag);
      if (*field.value) {
        sub->add_flag("!--no-" + flag, *field.value, field.help);
      } else {
        sub->add_flag("--" + flag, *field.value, field.help);
      }
    } else {
      RegisterOptionFlag(field.value, "--" + flag);
      CLI::Option* option = sub->add_option("--" + flag, *field.value, field.help);
      if constexpr (std::is_same_v<T, std::vector<std::string>>) {
        option->delimiter(',');  // names: "a,b" or "a b"
      } else if constexpr (!::p4d::internal::IsList<T>::value) {
        option->capture_default_str();
      }
    }
  }

  template <typename E>
  void operator()(const EnumField<E>& field) const {
    std::map<std::string, E> names;
    std::string type_name;
    for (const Choice<E>& choice : field.choices) {
      names[choice.name] = choice.value;
      type_name += (type_name.empty() ? "" : "|") + std::string(choice.name);
    }
    sub->add_option("--" + prefix + Dashed(field.name), *field.value, field.help)
        ->transform(CLI::Validator(
            [names, type_name](std::string& input) -> std::string {
              const auto it = names.find(input);
              if (it == names.end()) return "expected " + type_name + ", found '" + input + "'";
              input = std::to_string(static_cast<int>(it->second));
              return "";
            },
            ""))
        ->type_name(type_name)
        ->default_str(ChoiceName(field.choices, *field.value));
  }
};

}  // namespace internal

// Adds one flag per field of `options` to `sub` (see the file comment).
template <typename Options>
void AddOptionFlags(CLI::App* sub, Options* options, const std::string& prefix = "") {
  options->VisitFields(internal::FlagAdder{sub, prefix});
}

// {field name: value} of every field: core/options_json.h.
using p4d::OptionsJson;

}  // namespace p4d::cli
