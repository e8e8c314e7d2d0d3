#include "core/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace p4d {
namespace fs = std::filesystem;

namespace {

// The longest file name a folder takes (POSIX NAME_MAX on Linux file systems).
constexpr size_t kMaxNameBytes = 255;

std::string HostName() {
  char host[64] = {};
  ::gethostname(host, sizeof(host) - 1);
  return host;
}

// "<name>.tmp.<host>.": the start of every temporary name of `name` on this host, with <name> cut so that a
// temporary name (this and a process id) stays within kMaxNameBytes.
std::string TempPrefix(const std::string& name, const std::string& host) {
  constexpr size_t kPidDigits = 10;
  const std::string suffix = ".tmp." + host + ".";
  const size_t room = kMaxNameBytes - std::min(kMaxNameBytes, suffix.size() + kPidDigits);
  return name.substr(0, room) + suffix;
}

// Removes the temporary files of `prefix` in `folder` left by processes of this host that are gone (killed before
// they committed or cleaned up). A live process's file, or another host's, is left alone.
void RemoveStaleTemporaries(const fs::path& folder, const std::string& prefix) {
  std::error_code error;
  for (fs::directory_iterator it(folder.empty() ? fs::path(".") : folder, error), end; !error && it != end;
       it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    // The process id, maybe followed by an extension (a temporary file written by a library that picks the format
    // by the name, e.g. "overlay.avi.tmp.host.123.avi").
    const std::string rest = name.substr(prefix.size());
    const size_t digits = rest.find_first_not_of("0123456789");
    const std::string pid_text = rest.substr(0, digits);
    if (pid_text.empty() || pid_text.size() > 9 || (digits != std::string::npos && rest[digits] != '.')) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    if (::kill(pid, 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

// The interruption tests' fault injection (tests/interrupt_test.sh): P4D_KILL_AT_COMMIT=N kills this process with
// SIGKILL at its N-th commit, after the temporary file is complete and before the rename;
// P4D_KILL_AFTER_COMMIT=N right after the N-th rename. Unset (always, outside those tests): no effect.
int64_t CommitFaultAt(const char* variable) {
  const char* value = std::getenv(variable);
  return value != nullptr ? std::atoll(value) : 0;
}

void MaybeKill(int64_t at, int64_t commit) {
  if (at > 0 && commit == at) ::kill(::getpid(), SIGKILL);
}

std::atomic<int64_t> g_commits{0};

}  // namespace

AtomicFile::AtomicFile(std::string final_path) : final_path_(std::move(final_path)) {
  const fs::path parent = fs::path(final_path_).parent_path();
  const std::string name = fs::path(final_path_).filename().string();
  if (name.size() > kMaxNameBytes) {
    throw InputError(final_path_, "file name", "at most " + std::to_string(kMaxNameBytes) + " bytes",
                     std::to_string(name.size()) + " bytes");
  }
  std::error_code error;
  if (!parent.empty() && !fs::is_directory(parent, error)) {
    throw InputError(final_path_, "output directory", "an existing directory", "'" + parent.string() + "' missing");
  }
  // Unique per process and host: shards of one batch on several nodes may write the same file of a shared folder.
  const std::string prefix = TempPrefix(name, HostName());
  RemoveStaleTemporaries(parent, prefix);
  temp_path_ = (parent / (prefix + std::to_string(::getpid()))).string();
}

std::string TemporaryPrefix(const std::string& final_path) {
  return TempPrefix(fs::path(final_path).filename().string(), HostName());
}

void RemoveStaleTemporaries(const std::string& final_path) {
  RemoveStaleTemporaries(fs::path(final_path).parent_path(), TemporaryPrefix(final_path));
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
  static const int64_t kill_at = CommitFaultAt("P4D_KILL_AT_COMMIT");
  static const int64_t kill_after = CommitFaultAt("P4D_KILL_AFTER_COMMIT");
  const int64_t commit = ++g_commits;
  MaybeKill(kill_at, commit);
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    throw InputError(final_path_, "output", "a successful rename", std::strerror(errno));
  }
  committed_ = true;
  MaybeKill(kill_after, commit);
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    if (!out) throw InputError(path, "output", "a writable file", std::strerror(errno));
    out.close();
    if (!out) throw InputError(path, "output", "a completely written file", std::strerror(errno));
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
