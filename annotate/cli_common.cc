#include "annotate/cli_common.h"

#include <fcntl.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include <fmt/core.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "geometry/episode.h"
#include "geometry/image.h"

namespace p4d::cli {
namespace {
std::string g_command_line;
std::vector<std::string> g_arguments;
CommandLineRunner g_runner = nullptr;
}  // namespace

void SetCommandLine(int argc, char** argv) {
  g_command_line.clear();
  g_arguments.assign(argv, argv + argc);
  for (int i = 0; i < argc; ++i) {
    if (i) g_command_line += ' ';
    g_command_line += argv[i];
  }
}

void SetCommandLineRunner(CommandLineRunner runner) { g_runner = runner; }
CommandLineRunner GetCommandLineRunner() { return g_runner; }

const std::string& CommandLine() { return g_command_line; }
const std::vector<std::string>& CommandArguments() { return g_arguments; }

std::string ProgramPath() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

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
  nlohmann::json out = summary;
  const CorruptJpegFrames corrupt = CorruptJpegFramesDecoded();
  if (corrupt.files > 0 && out.is_object()) {
    out["corrupt_jpeg_frames"] = {{"files", corrupt.files}, {"first", corrupt.first}};
  }
  WriteFileAtomically(path, out.dump(2) + "\n");
  if (corrupt.files > 0) {
    std::fputs(fmt::format("p4d: JPEG frames with corrupt data, decoded as libjpeg repaired them: {} (first: {}); "
                           "corrupt_jpeg_frames in the summary\n",
                           corrupt.files, corrupt.first)
                   .c_str(),
               stderr);
  }
  std::fputs(fmt::format("summary: {}\n", path).c_str(), stderr);
}

std::string SummaryPath(const std::string& summary_flag, const std::string& output_path) {
  return summary_flag.empty() ? DefaultSummaryPath(output_path) : summary_flag;
}

void AppendGiven(std::vector<std::string>* inputs, std::initializer_list<std::string> given) {
  for (const std::string& path : given) {
    if (!path.empty()) inputs->push_back(path);
  }
}

std::string DefaultSummaryPath(const std::string& output_path) {
  std::filesystem::path path(output_path);
  path.replace_extension("");
  return path.string() + ".summary.json";
}

namespace {

// The canonical path of `path`, or of its nearest existing ancestor joined with the rest (weakly_canonical).
std::filesystem::path Canonical(const std::string& path) {
  std::error_code error;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(path, error);
  return error ? std::filesystem::absolute(path).lexically_normal() : canonical;
}

void CheckNotAnInput(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs) {
  const std::filesystem::path out = Canonical(path);
  for (const std::string& input : inputs) {
    if (Canonical(input) == out) {
      throw InputError(path, flag, "an output path that is not one of the command's inputs", "'" + input + "'");
    }
  }
}

// An output folder is not an input image's folder nor inside one (`segment -o EP/cam0/rgb` would put masks among
// the images that the next run lists as frames).
void CheckNotInImageFolder(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::set<std::string> folders;
  for (const std::string& input : inputs) {
    std::string extension = fs::path(input).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
    if (extension == ".png" || extension == ".jpg" || extension == ".jpeg") {
      folders.insert(fs::path(input).parent_path().string());
    }
  }
  const fs::path out = Canonical(path);
  for (const std::string& folder : folders) {
    const fs::path images = Canonical(folder.empty() ? "." : folder);
    const auto [end, unused] = std::mismatch(images.begin(), images.end(), out.begin(), out.end());
    if (end == images.end()) {
      throw InputError(path, flag, "an output folder outside the input's image folders", "inside '" + folder + "'");
    }
  }
}

}  // namespace

namespace {

// The longest name of one path component (NAME_MAX on Linux file systems).
constexpr size_t kMaxNameBytes = 255;

// Every component of `path` fits kMaxNameBytes, and no existing part of it is a symlink loop or a file where a
// folder must be.
void CheckPathParts(const std::string& flag, const std::string& path, const char* expected) {
  namespace fs = std::filesystem;
  for (const fs::path& part : fs::path(path)) {
    if (part.string().size() > kMaxNameBytes) {
      throw InputError(path, flag, "names of at most " + std::to_string(kMaxNameBytes) + " bytes per folder or file",
                       "one of " + std::to_string(part.string().size()));
    }
  }
  const fs::path absolute = fs::absolute(path);
  for (fs::path p = absolute; !p.empty() && p != p.parent_path(); p = p.parent_path()) {
    std::error_code error;
    const fs::file_status status = fs::status(p, error);
    if (error && error != std::errc::no_such_file_or_directory) {
      throw InputError(path, flag, expected, "'" + p.string() + "': " + error.message());
    }
    if (p != absolute && fs::exists(status) && !fs::is_directory(status)) {
      throw InputError(path, flag, expected, "'" + p.string() + "' is a file");
    }
  }
}

// The folder takes new files: one is created and removed (permissions alone do not tell, e.g. for root or a
// read-only mount).
void CheckWritable(const std::string& flag, const std::string& path, const std::filesystem::path& folder) {
  const std::string probe = (folder / (".p4d_write_check." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) {
    throw InputError(path, flag, "an output in a writable folder", "'" + folder.string() + "': " + std::strerror(errno));
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace

void CheckOutputFile(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  CheckPathParts(flag, path, "an output file in a folder");
  std::error_code error;
  if (fs::is_directory(path, error)) throw InputError(path, flag, "an output file", "an existing folder");
  const fs::path parent = fs::absolute(path).parent_path();
  if (!fs::is_directory(parent, error)) {
    throw InputError(path, flag, "an output file in an existing folder", "no folder '" + parent.string() + "'");
  }
  CheckNotAnInput(flag, path, inputs);
  CheckWritable(flag, path, parent);
}

void CheckOutputFolder(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  CheckPathParts(flag, path, "an output folder");
  std::error_code error;
  if (fs::exists(path, error) && !fs::is_directory(path, error)) {
    throw InputError(path, flag, "an output folder", "an existing file");
  }
  CheckNotAnInput(flag, path, inputs);
  CheckNotInImageFolder(flag, path, inputs);
  fs::path existing = fs::absolute(path);
  while (!existing.empty() && !fs::exists(existing, error)) existing = existing.parent_path();
  if (!existing.empty()) CheckWritable(flag, path, existing);
}

void RequireTracksOfEpisode(const std::string& tracks_path, const Tracks& tracks, const Episode& episode) {
  const int frames = episode.num_frames();
  if (tracks.num_frames != frames) {
    throw InputError(tracks_path, "frames", fmt::format("{} frame{} (as episode {})", frames, frames == 1 ? "" : "s",
                                                        episode.path),
                     std::to_string(tracks.num_frames));
  }
  if (!tracks.frame_numbers.empty() && tracks.frame_numbers != episode.frames) {
    throw InputError(tracks_path, "frame_numbers",
                     fmt::format("the frame numbers of episode {} ({}..{})", episode.path, episode.frames.front(),
                                 episode.frames.back()),
                     fmt::format("{}..{}", tracks.frame_numbers.front(), tracks.frame_numbers.back()));
  }
}

std::vector<int64_t> FrameNumbersOf(const Tracks& tracks) {
  if (!tracks.frame_numbers.empty()) return tracks.frame_numbers;
  std::vector<int64_t> frames(tracks.num_frames);
  for (int t = 0; t < tracks.num_frames; ++t) frames[t] = t;
  return frames;
}

void RequireFramesPosed(const std::string& tracks_path, const std::vector<int64_t>& frames, const RigCamera& camera,
                        const std::string& rig_path) {
  if (!camera.is_moving()) return;
  for (const int64_t frame : frames) {
    if (camera.world_from_camera_per_frame.count(frame) == 0) {
      throw InputError(tracks_path, "frame_numbers",
                       "frames camera '" + camera.name + "' of " + rig_path + " has poses for",
                       "frame " + std::to_string(frame));
    }
  }
}

std::vector<std::string> EpisodeInputs(const Episode& episode) {
  namespace fs = std::filesystem;
  std::vector<std::string> inputs;
  const std::optional<DemoPath> demo = ParseDemoPath(episode.path);
  const std::string folder = demo ? demo->file : episode.path;
  inputs.push_back(folder);
  for (const char* name : {"rig.yaml", "masks.yaml", "intrinsics.yaml", "timestamps.txt", "rgb.txt", "depth.txt",
                           "groundtruth.txt", "actions.csv", "proprio.csv"}) {
    if (fs::exists(fs::path(folder) / name)) inputs.push_back((fs::path(folder) / name).string());
  }
  for (const auto& camera : episode.files) {
    for (const FrameFiles& files : camera) {
      for (const std::string* file : {&files.rgb, &files.depth, &files.mask}) {
        if (!file->empty()) inputs.push_back(*file);
      }
    }
  }
  return inputs;
}

std::string Count(size_t count, const std::string& noun) {
  return std::to_string(count) + " " + noun + (count == 1 ? "" : "s");
}

void Log(const std::string& command, const std::string& message) {
  std::fputs(fmt::format("p4d {}: {}\n", command, message).c_str(), stderr);
}

void KeepLargeAllocations() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

void OneMallocArena() { mallopt(M_ARENA_MAX, 1); }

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
