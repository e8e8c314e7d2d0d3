// Shared by the libFuzzer harnesses (fuzz/*_fuzz.cc): a reader gets the fuzzer's bytes as a file, and any
// failure other than an InputError (bad input, the expected answer) escapes, so that libFuzzer reports it:
// InternalError, std::bad_alloc, any other exception (std::terminate), and whatever ASan / UBSan catch.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace p4d::fuzz {

// A folder of this process's own under the system's temporary folder, created once and reused by every input.
inline const std::filesystem::path& WorkFolder() {
  static const std::filesystem::path folder = [] {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("p4d_fuzz." + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return folder;
}

// Writes `size` bytes to WorkFolder()/name and returns the path.
inline std::string WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::filesystem::path path = WorkFolder() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), size);
  return path.string();
}

// Runs `read`; an InputError is the reader's correct answer to bad input and is swallowed. So is a
// std::filesystem::filesystem_error, which the readers let through for paths the file system refuses (a file name
// over NAME_MAX that a rig names, a symlink loop): it names the path, and the CLI reports it as bad input (exit 2).
template <typename Read>
void ExpectOnlyInputErrors(Read&& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::filesystem::filesystem_error&) {
  }
}

}  // namespace p4d::fuzz
