#include "annotate/cli_common.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include <fmt/core.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/episode.h"

namespace p4d::cli {
namespace {
std::string g_command_line;
}  // namespace

void SetCommandLine(int argc, char** argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) {
    if (i) g_command_line += ' ';
    g_command_line += argv[i];
  }
}

const std::string& CommandLine() { return g_command_line; }

ProgressBar::ProgressBar() : tty_(::isatty(STDERR_FILENO) != 0) {}

void ProgressBar::Start(const std::string& what, int64_t total) {
  what_ = what;
  total_ = total;
  done_ = 0;
  last_percent_ = -1;
  start_ = std::chrono::steady_clock::now();
  Draw();
}

void ProgressBar::Advance(int64_t steps) {
  done_ += steps;
  Draw();
}

void ProgressBar::Finish() {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) std::fputs("\r\033[K", stderr);
  std::fputs(fmt::format("[{}] {} steps in {:.2f} s\n", what_, done_, seconds).c_str(), stderr);
}

void ProgressBar::Draw() {
  if (!tty_ || total_ <= 0) return;
  const int percent = static_cast<int>(100 * done_ / total_);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  const int width = 30, filled = width * percent / 100;
  std::fputs(fmt::format("\r[{}] [{}{}] {}/{} ({}%)", what_, std::string(filled, '#'), std::string(width - filled, '.'),
                         done_, total_, percent)
                 .c_str(),
             stderr);
  std::fflush(stderr);
}

void WriteSummary(const nlohmann::json& summary, const std::string& path) {
  WriteFileAtomically(path, summary.dump(2) + "\n");
  std::fputs(fmt::format("summary: {}\n", path).c_str(), stderr);
}

std::string DefaultSummaryPath(const std::string& output_path) {
  std::filesystem::path path(output_path);
  path.replace_extension("");
  return path.string() + ".summary.json";
}

void Log(const std::string& command, const std::string& message) {
  std::fputs(fmt::format("p4d {}: {}\n", command, message).c_str(), stderr);
}

void KeepLargeAllocations() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

Rig RigOfTracks(const std::string& tracks_path, const Tracks& tracks, const std::string& rig_flag,
                std::string* source) {
  namespace fs = std::filesystem;
  if (!rig_flag.empty()) {
    *source = rig_flag;
    return ReadRig(rig_flag);
  }
  const fs::path next_to = fs::path(tracks_path).parent_path() / "rig.yaml";
  if (fs::exists(next_to)) {
    *source = next_to.string();
    return ReadRig(next_to.string());
  }
  const std::string episode = EpisodeNamedBy(tracks);
  if (!episode.empty()) {
    *source = episode;
    return OpenEpisode(episode).rig;
  }
  const std::string& named = tracks.metadata.episode;
  throw InputError(tracks_path, "rig", "--rig, a rig.yaml next to the tracks file, or the episode its metadata names",
                   named.empty() ? "none of them" : "none of them ('" + named + "' is no episode folder here)");
}

std::string EpisodeNamedBy(const Tracks& tracks) {
  const std::string& episode = tracks.metadata.episode;
  return !episode.empty() && std::filesystem::is_directory(episode) ? episode : "";
}

}  // namespace p4d::cli
