// Error types shared by every P4D library.
//
// P4D distinguishes three kinds of failure:
//  - bad input (a missing file, a wrongly typed field, an option out of range): InputError. The CLI prints its
//    one-line message and exits with code 2. The message names the file (or option), the field, what was
//    expected and what was found.
//  - bugs (a broken internal invariant): InternalError, raised by P4D_CHECK. The CLI exits with code 1.
//  - expected outcomes (a tag not seen, a track lost) are not errors at all; stages count them in their
//    summaries.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace p4d {

// Bad input. `where` is a file path or, for options, the name of the option struct ("LiftOptions").
class InputError : public std::runtime_error {
 public:
  // Builds "where: field: expected <expected>, found <found>".
  InputError(const std::string& where, const std::string& field, const std::string& expected,
             const std::string& found);
  // A free-form one-line message for the rare case that does not fit the pattern above.
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A broken internal invariant: a bug in P4D, never the user's fault.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& message) : std::logic_error(message) {}
};

// The command-line flag bound to an option field, by the field's address: the CLI (annotate/option_flags.h)
// registers each flag it adds, so that an out-of-range message names what the user typed. Null when none is.
void RegisterOptionFlag(const void* field, const std::string& flag);
const std::string* OptionFlag(const void* field);

// Throws InputError for an option field out of range, with the message "Struct.field = value (must be ...)",
// e.g. `LiftOptions.max_depth_m = -1 (must be > min_depth_m)`, preceded by the field's flag when it has one
// (`--max-depth-m: LiftOptions.max_depth_m = -1 (must be > min_depth_m)`).
template <typename T>
void CheckOption(bool ok, const char* struct_name, const char* field, const T& value, const char* rule) {
  if (ok) return;
  std::ostringstream message;
  if (const std::string* flag = OptionFlag(&value)) message << *flag << ": ";
  message << struct_name << "." << field << " = " << value << " (" << rule << ")";
  throw InputError(message.str());
}

namespace internal {
[[noreturn]] void FailCheck(const char* file, int line, const char* condition, const std::string& message);
}  // namespace internal

}  // namespace p4d

// Internal consistency check: throws p4d::InternalError with file, line and condition when `condition` is false.
#define P4D_CHECK(condition, message)                                                   \
  do {                                                                                  \
    if (!(condition)) ::p4d::internal::FailCheck(__FILE__, __LINE__, #condition, (message)); \
  } while (0)
