// Options declared once. Every options struct of a stage lists its fields in one member template,
//
//   template <typename Visit> void VisitFields(Visit&& visit) {
//     visit(Field<int>{"num_points", &num_points, "Queries sampled", Between(1, 100000)});
//     visit(EnumField<Parts>{"parts", &parts, "Rigid parts: ...", kPartsChoices});
//   }
//
// and that list drives its Check() (CheckFields: every number inside its range, with the message
// "Struct.field = value (must be ...)"), the command line (annotate/option_flags.h: the flag is the field's name with
// dashes, `num_points` -> `--num-points`; a bool that defaults to true becomes `--no-<name>`) and the JSON summaries
// (the field's name is the key; an enum writes its choice's name). Rules between fields (max > min, odd sizes) stay in
// Check() after CheckFields. Names carry units as suffixes (`_m`, `_px`, `_s`, `_deg`, `_rel` for fractions).
#pragma once

#include <array>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace p4d {

// The values a number may take: [min, max], either end open, unbounded by default.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
  const char* note = nullptr;  // appended to the rule, e.g. "0 = off"

  bool Contains(double x) const {
    return (min_open ? x > min : x >= min) && (max_open ? x < max : x <= max);
  }
  // "must be in [1, 100000]", "must be > 0", "must be >= 0 (0 = off)"
  std::string Rule() const {
    std::ostringstream rule;
    // Whole bounds as integers ("10000000", not "1e+07").
    const auto bound = [](double x) {
      std::ostringstream text;
      if (x == static_cast<double>(static_cast<long long>(x))) {
        text << static_cast<long long>(x);
      } else {
        text << x;
      }
      return text.str();
    };
    const bool low = min > -std::numeric_limits<double>::infinity();
    const bool high = max < std::numeric_limits<double>::infinity();
    if (low && high) {
      rule << "must be in " << (min_open ? "(" : "[") << bound(min) << ", " << bound(max) << (max_open ? ")" : "]");
    } else if (low) {
      rule << "must be " << (min_open ? "> " : ">= ") << bound(min);
    } else if (high) {
      rule << "must be " << (max_open ? "< " : "<= ") << bound(max);
    } else {
      rule << "any value";
    }
    if (note != nullptr) rule << " (" << note << ")";
    return rule.str();
  }
};

inline Range Any() { return {}; }
inline Range AtLeast(double min, const char* note = nullptr) { return {min, Range{}.max, false, false, note}; }
inline Range Above(double min, const char* note = nullptr) { return {min, Range{}.max, true, false, note}; }
inline Range Between(double min, double max, const char* note = nullptr) { return {min, max, false, false, note}; }
// (min, max]
inline Range AboveUpTo(double min, double max, const char* note = nullptr) { return {min, max, true, false, note}; }
// (min, max)
inline Range Inside(double min, double max, const char* note = nullptr) { return {min, max, true, true, note}; }

// A field of an options struct: a number, bool, string, or a list (std::vector, std::array) of numbers or strings.
template <typename T>
struct Field {
  const char* name;  // snake_case: the JSON key; the CLI flag is --name with dashes
  T* value;
  const char* help;  // meaning, unit, range: the CLI's help text
  Range range = {};  // numbers and lists of numbers: checked by CheckFields
};

// One choice of an enum option: its name on the command line and in JSON, and its value.
template <typename E>
struct Choice {
  const char* name;
  E value;
};

template <typename E>
struct EnumField {
  const char* name;
  E* value;
  const char* help;
  std::vector<Choice<E>> choices;
};

// The name of an enum value among its choices ("?" for a value that is none of them, a bug).
template <typename E>
const char* ChoiceName(const std::vector<Choice<E>>& choices, E value) {
  for (const Choice<E>& choice : choices) {
    if (choice.value == value) return choice.name;
  }
  return "?";
}

namespace internal {

template <typename T>
struct IsList : std::false_type {};
template <typename T>
struct IsList<std::vector<T>> : std::true_type {};
template <typename T, size_t N>
struct IsList<std::array<T, N>> : std::true_type {};

struct FieldChecker {
  const char* struct_name;
  template <typename T>
  void operator()(const Field<T>& field) const {
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      const double value = static_cast<double>(*field.value);
      // NaN is inside no range, Any() included: say what it must be.
      CheckOption(field.range.Contains(value), struct_name, field.name, *field.value,
                  value != value ? "must be a finite number" : field.range.Rule().c_str());
    } else if constexpr (IsList<T>::value) {
      if constexpr (std::is_arithmetic_v<typename T::value_type>) {
        for (const auto& element : *field.value) {
          CheckOption(field.range.Contains(static_cast<double>(element)), struct_name, field.name, element,
                      field.range.Rule().c_str());
        }
      }
    }
  }
  template <typename E>
  void operator()(const EnumField<E>&) const {}  // the CLI and JSON readers only take its choices
};

}  // namespace internal

// Visits the fields of a const options struct (the visitors read only).
template <typename Options, typename Visit>
void VisitFields(const Options& options, Visit&& visit) {
  const_cast<Options&>(options).VisitFields(visit);
}

// Every number of `options` inside its field's range; InputError("Struct.field = value (must be ...)") otherwise.
template <typename Options>
void CheckFields(const Options& options, const char* struct_name) {
  VisitFields(options, internal::FieldChecker{struct_name});
}

}  // namespace p4d
