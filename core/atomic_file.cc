#include "core/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace p4d {
namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string final_path) : final_path_(std::move(final_path)) {
  fs::path parent = fs::path(final_path_).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) {
    throw InputError(final_path_, "output directory", "an existing directory", "'" + parent.string() + "' missing");
  }
  // Unique per process and host: shards of one batch on several nodes may write the same file of a shared folder.
  char host[64] = {};
  ::gethostname(host, sizeof(host) - 1);
  temp_path_ = final_path_ + ".tmp." + host + "." + std::to_string(::getpid());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove(temp_path_, ignored);
  }
}

void AtomicFile::Commit() {
  if (!fs::exists(temp_path_)) {
    throw InputError(final_path_, "output", "a written temporary file", "none at '" + temp_path_ + "'");
  }
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    throw InputError(final_path_, "output", "a successful rename", std::strerror(errno));
  }
  committed_ = true;
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) throw InputError(path, "output", "a writable file", "write failure");
  }
  file.Commit();
}

std::string ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "file", "a readable file", fs::exists(path) ? "unreadable" : "no such file");
  std::ostringstream contents;
  contents << in.rdbuf();
  return contents.str();
}

}  // namespace p4d
