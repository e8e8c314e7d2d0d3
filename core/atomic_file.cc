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
#include <mutex>
#include <sstream>
#include <unordered_set>
#include <vector>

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
// temporary name (this, a process id and an extension such as ".mp4" or ".replaced") stays within kMaxNameBytes.
std::string TempPrefix(const std::string& name, const std::string& host) {
  constexpr size_t kPidDigits = 10;
  constexpr size_t kExtensionBytes = 10;
  const std::string suffix = ".tmp." + host + ".";
  const size_t room = kMaxNameBytes - std::min(kMaxNameBytes, suffix.size() + kPidDigits + kExtensionBytes);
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

// The copy of a file a run replaced ends its temporary prefix and process id with this.
constexpr const char* kReplacedSuffix = ".replaced";

// What the OutputRun alive has done, in order: undone from the last when it fails.
struct RunStep {
  enum Kind { kCreatedFile, kReplacedFile, kCreatedFolder } kind;
  std::string path;
  std::string replaced_copy;  // kReplacedFile: where the old file is kept until the run ends
};

class RunRecord {
 public:
  // A process that calls exit() during a run (p4d batch's "some entries failed") keeps what it wrote.
  ~RunRecord() {
    if (active_) End(true);
  }
  void Begin() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (active_) throw InternalError("an OutputRun is already alive");
    active_ = true;
  }
  // Renames `temp` to `final_path`; within a run, remembers whether that created or replaced the file. Returns
  // errno of a failed rename (0 on success).
  int Commit(const std::string& temp, const std::string& final_path) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string key = fs::absolute(final_path).lexically_normal().string();
    if (!active_ || paths_.count(key) > 0) return Rename(temp, final_path);
    std::error_code error;
    RunStep step{RunStep::kCreatedFile, final_path, ""};
    if (fs::is_regular_file(fs::symlink_status(final_path, error))) {
      // A hard link keeps the old file while the rename replaces its name atomically.
      step = {RunStep::kReplacedFile, final_path, temp + kReplacedSuffix};
      if (::link(final_path.c_str(), step.replaced_copy.c_str()) != 0) step.kind = RunStep::kCreatedFile;
    }
    const int failed = Rename(temp, final_path);
    if (failed != 0) {
      if (step.kind == RunStep::kReplacedFile) fs::remove(step.replaced_copy, error);
      return failed;
    }
    paths_.insert(key);
    steps_.push_back(step);
    return 0;
  }
  void CreatedFolder(const std::string& path) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (active_) steps_.push_back({RunStep::kCreatedFolder, path, ""});
  }
  // Forgets the run without touching its steps (a forked child's copy of its parent's run).
  void Forget() {
    steps_.clear();
    paths_.clear();
    active_ = false;
  }
  // Keeps (removes the copies of replaced files) or undoes every step, and ends the run.
  void End(bool keep) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::error_code ignored;
    for (auto step = steps_.rbegin(); step != steps_.rend(); ++step) {
      if (step->kind == RunStep::kReplacedFile) {
        if (keep || std::rename(step->replaced_copy.c_str(), step->path.c_str()) != 0) {
          fs::remove(step->replaced_copy, ignored);
        }
      } else if (!keep && step->kind == RunStep::kCreatedFile) {
        fs::remove(step->path, ignored);
      } else if (!keep) {
        fs::remove_all(step->path, ignored);
      }
    }
    steps_.clear();
    paths_.clear();
    active_ = false;
  }

 private:
  static int Rename(const std::string& from, const std::string& to) {
    return std::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
  }
  std::mutex mutex_;
  bool active_ = false;
  std::vector<RunStep> steps_;
  std::unordered_set<std::string> paths_;  // the files committed, absolute
};

RunRecord& Record() {
  static RunRecord record;
  return record;
}

}  // namespace

OutputRun::OutputRun() { Record().Begin(); }

OutputRun::~OutputRun() { Record().End(false); }

void OutputRun::Keep() { Record().End(true); }

void ForgetOutputRunInChild() { Record().Forget(); }

void CreateOutputFolders(const std::string& path) {
  fs::path outermost;
  for (fs::path p = fs::absolute(path).lexically_normal(); !p.empty() && !fs::exists(p); p = p.parent_path()) {
    outermost = p;
    if (p == p.parent_path()) break;
  }
  fs::create_directories(path);
  if (!outermost.empty()) Record().CreatedFolder(outermost.string());
}

void CommitFolder(const std::string& staging, const std::string& final_path) {
  fs::rename(staging, final_path);
  Record().CreatedFolder(final_path);
}

AtomicFile::AtomicFile(std::string final_path, const std::string& temp_extension)
    : final_path_(std::move(final_path)) {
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
  temp_path_ = (parent / (prefix + std::to_string(::getpid()) + temp_extension)).string();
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
  if (const int failed = Record().Commit(temp_path_, final_path_)) {
    throw InputError(final_path_, "output", "a successful rename", std::strerror(failed));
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
