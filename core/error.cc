#include "core/error.h"

namespace p4d {

InputError::InputError(const std::string& where, const std::string& field, const std::string& expected,
                       const std::string& found)
    : std::runtime_error(where + ": " + field + ": expected " + expected + ", found " + found) {}

namespace internal {
void FailCheck(const char* file, int line, const char* condition, const std::string& message) {
  throw InternalError(std::string(file) + ":" + std::to_string(line) + ": check failed: " + condition +
                      (message.empty() ? "" : ": " + message));
}
}  // namespace internal

}  // namespace p4d
