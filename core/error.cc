#include "core/error.h"

#include <map>
#include <mutex>

namespace p4d {
namespace {
std::mutex g_flags_mutex;
std::map<const void*, std::string>& Flags() {
  static std::map<const void*, std::string> flags;
  return flags;
}
}  // namespace

void RegisterOptionFlag(const void* field, const std::string& flag) {
  const std::lock_guard<std::mutex> lock(g_flags_mutex);
  Flags()[field] = flag;
}

const std::string* OptionFlag(const void* field) {
  const std::lock_guard<std::mutex> lock(g_flags_mutex);
  const auto it = Flags().find(field);
  return it == Flags().end() ? nullptr : &it->second;
}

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
