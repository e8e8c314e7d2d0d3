// Shared pieces of the p4d command line: the progress bar, JSON summaries, and option helpers.
#pragma once

#include <chrono>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"

#include "geometry/episode.h"
#include "geometry/rig.h"
#include "tracks/tracks.h"

namespace p4d::cli {

// The command line as typed, for the provenance stored in outputs; CommandArguments() holds it word by word
// (argv, the program first).
void SetCommandLine(int argc, char** argv);
const std::string& CommandLine();
const std::vector<std::string>& CommandArguments();
// This program's file (/proc/self/exe resolved): p4d, or p4d-train.
std::string ProgramPath();

// The whole command line of this program as main() runs it (parse, run, the exit code and error line of
// main.cc), for a child of p4d batch that runs its entry's command without starting the program again:
// main() registers it; null until then (library use, unit tests).
using CommandLineRunner = int (*)(int argc, char** argv);
void SetCommandLineRunner(CommandLineRunner runner);
CommandLineRunner GetCommandLineRunner();

// Progress bar on stderr. On a terminal it redraws one line; otherwise it prints one line per finished phase with
// its duration, so CI logs stay short.
class ProgressBar : public Progress {
 public:
  ProgressBar();
  void Start(const std::string& what, int64_t total) override;
  void Advance(int64_t steps) override;
  void Finish() override;

 private:
  void Draw();
  bool tty_;
  std::string what_;
  int64_t total_ = 0;
  int64_t done_ = 0;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point start_;
};

// Writes `summary` as pretty JSON to `path` (atomically) and logs "summary: <path>" on stderr. When this process
// decoded JPEG frames with corrupt data (geometry/image.h), the summary gets "corrupt_jpeg_frames": {"files": N,
// "first": "PATH: libjpeg's warning"} and stderr a line saying so.
void WriteSummary(const nlohmann::json& summary, const std::string& path);

// The --summary path: `summary_flag` when given, else DefaultSummaryPath(output).
std::string SummaryPath(const std::string& summary_flag, const std::string& output_path);

// Appends the non-empty paths of `given` (optional input flags) to `inputs`.
void AppendGiven(std::vector<std::string>* inputs, std::initializer_list<std::string> given);

// "<output without extension>.summary.json" next to an output file.
std::string DefaultSummaryPath(const std::string& output_path);

// Keeps large freed blocks in glibc's heap instead of returning them to the system at once: training allocates
// and frees activations of hundreds of MB every step, and mmap + page faults for each made steps 1.7x slower
// (docs/benchmarks.md). Process-wide; called by the commands that train.
void KeepLargeAllocations();
// Every thread allocates from glibc's main arena: a helper thread (the overlay's video encoder) would otherwise get
// an arena of its own, whose freed memory the main thread cannot reuse (+5 MB of peak memory at 2000 frames).
void OneMallocArena();

// The episode folder a tracks file names in its metadata, or "" when it names none or something else (simulated
// ground truth names its model file).
std::string EpisodeNamedBy(const Tracks& tracks);

// The rig of a tracks file's cameras: `rig_flag` (--rig) when given; else the rig.yaml next to the tracks file; else
// the episode the tracks file names in its metadata, opened in whatever layout it has (a TUM folder, say). `source`
// says which. InputError naming the tracks file when none is there.
Rig RigOfTracks(const std::string& tracks_path, const Tracks& tracks, const std::string& rig_flag,
                std::string* source);

// Output paths, checked before any work (InputError naming the flag): an output file must not be an existing folder
// nor one of `inputs` (compared as canonical paths, through symlinks), and its folder must be creatable; an output
// folder must not be an existing file nor one of `inputs`.
void CheckOutputFile(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs);
void CheckOutputFolder(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs);

// `tracks` (read from `tracks_path`) are of `episode`'s frames: as many, and the same frame numbers when the tracks
// have them. InputError naming the tracks file otherwise.
void RequireTracksOfEpisode(const std::string& tracks_path, const Tracks& tracks, const Episode& episode);

// A tracks file's frame numbers (0..T-1 when it stores none).
std::vector<int64_t> FrameNumbersOf(const Tracks& tracks);

// Every one of `frames` (the frame numbers of the tracks file `tracks_path`) has a pose of `camera` (read from
// `rig_path`) when the camera moves; InputError naming the tracks file and its field frame_numbers otherwise. A fixed
// camera has one pose for every frame: its frame numbers do not matter.
void RequireFramesPosed(const std::string& tracks_path, const std::vector<int64_t>& frames, const RigCamera& camera,
                        const std::string& rig_path);

// The files and folder an episode is read from (its folder, rig, lists, masks.yaml, every frame's images).
std::vector<std::string> EpisodeInputs(const Episode& episode);

// "1 camera", "3 cameras": a count and its noun, singular or plural.
std::string Count(size_t count, const std::string& noun);

// Logs one line on stderr: "p4d <command>: <message>".
void Log(const std::string& command, const std::string& message);

}  // namespace p4d::cli
