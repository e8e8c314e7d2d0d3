// p4d batch INPUT -o OUT: `p4d annotate` over a dataset — a folder of episodes or a CSV manifest — one worker process
// per entry (a crash stays in its entry), up to --jobs at once, resumable: an entry whose output is complete is
// kept, an interrupted one is completed by annotate's own resume, a failing one is recorded with its error and the
// batch goes on. OUT/index.json lists every entry (status, frames, points, visible share, seconds, error), rewritten
// atomically after each one. Exit 0 when every entry is done, 3 when some failed, 2 for bad input.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

constexpr int kSomeFailedExitCode = 3;  // the batch ran, some entries failed (their errors are in index.json)

struct BatchArgs {
  std::string input;
  std::string output;
  int jobs = 1;
  int max_failures = -1;
  std::string annotate_options;
};

struct Entry {
  std::string key;   // the output folder's name under OUT
  std::string path;  // the episode
  std::string status = "pending";  // pending, done, kept (done by an earlier run), failed
  std::string error;
  double seconds = 0;
  nlohmann::json track = nlohmann::json::object();  // frames, points, visible_fraction from annotate's summary
};

bool IsEpisode(const fs::path& folder) {
  return fs::exists(folder / "rig.yaml") || (fs::exists(folder / "rgb.txt") && fs::exists(folder / "depth.txt"));
}

void CheckKey(const std::string& where, const std::string& key) {
  static const std::regex kKey("[A-Za-z0-9_][A-Za-z0-9_.-]*");
  if (!std::regex_match(key, kKey)) {
    throw InputError(where, "key", "a folder name of letters, digits, '_', '.', '-' (not starting with '.')", "'" + key + "'");
  }
}

// The entries: every episode folder directly under INPUT (sorted by name), or the rows of a CSV manifest
// ("path[,key]"; '#' comments, a "path,key" header allowed; relative paths from the manifest's folder; the key
// defaults to the path's last folder name).
std::vector<Entry> ReadEntries(const std::string& input) {
  std::vector<Entry> entries;
  const fs::path in(input);
  if (fs::is_directory(in)) {
    for (const fs::directory_entry& d : fs::directory_iterator(in)) {
      if (!d.is_directory() || !IsEpisode(d.path())) continue;
      Entry e;
      e.key = d.path().filename().string();
      e.path = d.path().string();
      entries.push_back(e);
    }
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
    if (entries.empty()) throw InputError(input, "folder", "episode folders (with rig.yaml, or TUM's rgb.txt and depth.txt)", "none");
  } else {
    if (in.extension() != ".csv") throw InputError(input, "input", "a folder of episodes or a .csv manifest", "another file");
    const std::string text = ReadFileToString(input);
    std::istringstream lines(text);
    std::string line;
    int number = 0;
    while (std::getline(lines, line)) {
      ++number;
      if (line.empty() || line[0] == '#' || line.rfind("path", 0) == 0) continue;
      const size_t comma = line.find(',');
      Entry e;
      fs::path path = line.substr(0, comma);
      if (path.is_relative()) path = in.parent_path() / path;
      e.path = path.lexically_normal().string();
      e.key = comma == std::string::npos ? path.lexically_normal().filename().string() : line.substr(comma + 1);
      CheckKey(input + ": line " + std::to_string(number), e.key);
      if (!IsEpisode(path)) throw InputError(input, "line " + std::to_string(number), "an episode folder", "'" + e.path + "'");
      entries.push_back(e);
    }
    if (entries.empty()) throw InputError(input, "entries", "at least one 'path[,key]' row", "none");
  }
  std::map<std::string, int> seen;
  for (const Entry& e : entries) {
    if (++seen[e.key] > 1) throw InputError(input, "key", "one entry per key", "'" + e.key + "' twice");
  }
  return entries;
}

void WriteIndex(const BatchArgs& args, const std::vector<Entry>& entries) {
  nlohmann::json list = nlohmann::json::array();
  int done = 0, failed = 0;
  for (const Entry& e : entries) {
    list.push_back({{"key", e.key}, {"episode", e.path}, {"status", e.status}, {"error", e.error},
                    {"seconds", e.seconds}, {"tracks", e.status == "done" || e.status == "kept" ? e.key + "/tracks.h5" : ""},
                    {"frames", e.track.value("frames", 0)}, {"points", e.track.value("points", 0)},
                    {"visible_fraction", e.track.value("visible_fraction", 0.0)}});
    done += e.status == "done" || e.status == "kept";
    failed += e.status == "failed";
  }
  WriteFileAtomically((fs::path(args.output) / "index.json").string(),
                      nlohmann::json({{"input", args.input}, {"entries", list}, {"done", done}, {"failed", failed},
                                      {"pending", static_cast<int>(entries.size()) - done - failed}})
                              .dump(2) +
                          "\n");
}

// Starts `p4d annotate` for the entry; its output goes to OUT/logs/KEY.log.
pid_t StartWorker(const BatchArgs& args, const Entry& e) {
  const std::string log = (fs::path(args.output) / "logs" / (e.key + ".log")).string();
  std::vector<std::string> argv = {"/proc/self/exe", "annotate", e.path, "-o", (fs::path(args.output) / e.key).string()};
  if (!args.annotate_options.empty()) argv.insert(argv.end(), {"--options", args.annotate_options});
  const pid_t pid = fork();
  if (pid != 0) return pid;
  std::FILE* out = std::freopen(log.c_str(), "w", stdout);
  if (out == nullptr || dup2(fileno(stdout), fileno(stderr)) < 0) _exit(1);
  std::vector<char*> c_argv;
  for (std::string& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  execv(c_argv[0], c_argv.data());
  _exit(1);
}

// The track summary annotate wrote for the entry (frames, points, visible_fraction).
nlohmann::json TrackSummary(const fs::path& summary) {
  const nlohmann::json track = nlohmann::json::parse(ReadFileToString(summary.string())).value("track", nlohmann::json::object());
  return track.is_object() ? track : nlohmann::json::object();
}

// What a finished worker left: its status, the last line of its log as the error, annotate's track summary.
void Finish(const BatchArgs& args, int wait_status, Entry* e) {
  const bool ok = WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
  const fs::path summary = fs::path(args.output) / e->key / "summary.json";
  if (ok && fs::exists(summary)) {
    e->status = "done";
    e->track = TrackSummary(summary);
    return;
  }
  e->status = "failed";
  std::istringstream log(ReadFileToString((fs::path(args.output) / "logs" / (e->key + ".log")).string()));
  std::string line;
  while (std::getline(log, line)) {
    if (line.find("error") != std::string::npos) e->error = line;
  }
  if (e->error.empty()) {
    e->error = WIFSIGNALED(wait_status) ? fmt::format("killed by signal {}", WTERMSIG(wait_status))
                                        : fmt::format("exit {}", WEXITSTATUS(wait_status));
  }
}

void RunBatchCommand(const BatchArgs& args) {
  if (args.jobs < 1) throw InputError("batch", "--jobs", "at least 1", std::to_string(args.jobs));
  std::vector<Entry> entries = ReadEntries(args.input);
  // OUT remembers the options its entries were made with: a rerun with the same ones completes it, other ones are
  // refused (annotate would refuse each entry) rather than mixing outputs.
  const std::string options = args.annotate_options.empty() ? "" : ReadFileToString(args.annotate_options);
  const fs::path marker = fs::path(args.output) / ".p4d_batch";
  if (fs::exists(marker) && ReadFileToString(marker.string()) != options) {
    throw InputError(marker.string(), "options", "the annotate options of this run (remove OUT or choose another)",
                     "those of an earlier run");
  }
  fs::create_directories(fs::path(args.output) / "logs");
  if (!fs::exists(marker)) WriteFileAtomically(marker.string(), options);
  // Entries finished by an earlier run are kept as they are.
  for (Entry& e : entries) {
    const fs::path summary = fs::path(args.output) / e.key / "summary.json";
    if (!fs::exists(summary)) continue;
    e.status = "kept";
    e.track = TrackSummary(summary);
  }
  WriteIndex(args, entries);
  ProgressBar progress;
  ProgressStart(&progress, "batch", static_cast<int64_t>(entries.size()));
  using Clock = std::chrono::steady_clock;
  std::map<pid_t, std::pair<size_t, Clock::time_point>> running;
  size_t next = 0;
  int failures = 0;
  auto stop = [&] { return args.max_failures >= 0 && failures > args.max_failures; };
  while (next < entries.size() || !running.empty()) {
    while (next < entries.size() && static_cast<int>(running.size()) < args.jobs && !stop()) {
      if (entries[next].status == "kept") {
        ProgressAdvance(&progress);
        ++next;
        continue;
      }
      running[StartWorker(args, entries[next])] = {next, Clock::now()};
      ++next;
    }
    if (running.empty()) break;
    int wait_status = 0;
    const pid_t pid = waitpid(-1, &wait_status, 0);
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    Entry& e = entries[it->second.first];
    e.seconds = std::chrono::duration<double>(Clock::now() - it->second.second).count();
    Finish(args, wait_status, &e);
    failures += e.status == "failed";
    running.erase(it);
    WriteIndex(args, entries);
    ProgressAdvance(&progress);
  }
  ProgressFinish(&progress);
  int done = 0;
  for (const Entry& e : entries) done += e.status == "done" || e.status == "kept";
  Log("batch", fmt::format("{} of {} entries done, {} failed{}; index: {}", done, entries.size(), failures,
                           stop() ? " (stopped after --max-failures)" : "",
                           (fs::path(args.output) / "index.json").string()));
  if (failures > 0) std::exit(kSomeFailedExitCode);
}

}  // namespace

void AddBatchCommand(CLI::App* app) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* sub = app->add_subcommand(
      "batch", "p4d annotate over a dataset (a folder of episodes or a CSV manifest of 'path[,key]' rows): one worker "
               "process per entry, resumable, failures recorded in OUT/index.json (exit 3 when some failed)");
  sub->add_option("INPUT", args->input, "A folder of episode folders, or a .csv manifest")->required();
  sub->add_option("-o,--output", args->output, "Output folder: OUT/<key>/ per entry, OUT/index.json, OUT/logs/")
      ->required();
  sub->add_option("--jobs", args->jobs, "Worker processes at once, >= 1")->capture_default_str();
  sub->add_option("--max-failures", args->max_failures,
                  "Stop starting entries after more than this many failures (-1 = never)")
      ->capture_default_str();
  sub->add_option("--annotate-options", args->annotate_options,
                  "Options file for every entry's p4d annotate (TOML/INI with an [annotate] section)");
  sub->callback([args] { RunBatchCommand(*args); });
}

}  // namespace p4d::cli
