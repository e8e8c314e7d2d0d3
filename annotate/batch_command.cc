// p4d batch INPUT -o OUT: `p4d annotate` over a dataset (annotate/batch_plan.h says what the entries are) — one
// worker process per entry (a crash stays in its entry), up to --jobs at once, resumable: an entry whose output is
// complete is kept, an interrupted one is completed by annotate's own resume, a failing one is recorded with its
// error and the batch goes on. Each finished entry leaves a record OUT/logs/<key>.json; OUT/index.json lists every
// entry (status, frames, points, visible share, seconds, peak memory, error), rewritten atomically after each one.
// --shard i/n runs one deterministic shard (several may run at once on one OUT), --merge only writes the index,
// --slurm submits the shards as a Slurm job array and the merge as a job after it.
// Exit 0 when every entry is done, 3 when some failed, 2 for bad input.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/batch_plan.h"
#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

constexpr int kSomeFailedExitCode = 3;  // the batch ran, some entries failed (their errors are in index.json)
constexpr double kKilobytesPerMegabyte = 1024.0;  // ru_maxrss is in kilobytes on Linux

struct BatchArgs {
  std::string input;
  std::string output;
  int jobs = 1;
  int max_failures = -1;
  std::string annotate_options;
  std::string mode = "annotate";  // annotate (the real pipeline) or replay (simulation ground truth of HDF5 demos)
  std::string simulate_options;
  std::string shard;  // "i/n", empty = all entries
  bool merge = false;
  bool slurm = false;
  bool slurm_dry_run = false;
  int slurm_shards = 4;
  int slurm_cpus_per_task = 1;
  std::string slurm_partition;
  std::string slurm_time;
  std::string slurm_memory;
  std::string sbatch = "sbatch";
};

// An entry and what is known of it.
struct EntryState {
  BatchEntry entry;
  std::string status = "pending";  // pending, done, kept (done by an earlier run), failed
  std::string error;
  double seconds = 0;
  double peak_memory_mb = 0;  // the worker's peak resident memory
  nlohmann::json track = nlohmann::json::object();  // frames, points, visible_fraction from annotate's summary
};

fs::path SummaryPath(const BatchArgs& args, const BatchEntry& e) { return fs::path(args.output) / e.key / "summary.json"; }
fs::path LogPath(const BatchArgs& args, const BatchEntry& e) { return fs::path(args.output) / "logs" / (e.key + ".log"); }
fs::path RecordPath(const BatchArgs& args, const BatchEntry& e) {
  return fs::path(args.output) / "logs" / (e.key + ".json");
}

// The track summary the worker wrote for the entry (frames, points, visible_fraction): annotate's `track` object,
// or simulate tracks' top-level fields.
nlohmann::json TrackSummary(const fs::path& summary) {
  const nlohmann::json json = nlohmann::json::parse(ReadFileToString(summary.string()));
  const nlohmann::json track = json.value("track", json);
  return track.is_object() ? track : nlohmann::json::object();
}

// The entry as OUT holds it now: done when annotate's summary is there, failed when its last record says so, else
// pending; seconds and memory from its record.
EntryState StateOnDisk(const BatchArgs& args, const BatchEntry& e) {
  EntryState state;
  state.entry = e;
  const fs::path record_path = RecordPath(args, e);
  nlohmann::json record = nlohmann::json::object();
  if (fs::exists(record_path)) record = nlohmann::json::parse(ReadFileToString(record_path.string()));
  state.seconds = record.value("seconds", 0.0);
  state.peak_memory_mb = record.value("peak_memory_mb", 0.0);
  if (fs::exists(SummaryPath(args, e))) {
    state.status = "done";
    state.track = TrackSummary(SummaryPath(args, e));
  } else if (record.value("status", "") == "failed") {
    state.status = "failed";
    state.error = record.value("error", "");
  }
  return state;
}

void WriteRecord(const BatchArgs& args, const EntryState& s) {
  WriteFileAtomically(RecordPath(args, s.entry).string(),
                      nlohmann::json({{"status", s.status}, {"error", s.error}, {"seconds", s.seconds},
                                      {"peak_memory_mb", s.peak_memory_mb}})
                              .dump(2) +
                          "\n");
}

// "N" of an HDF5 entry's demo_N: the --demo of the simulate commands.
std::string DemoNumber(const BatchEntry& e) { return e.demo.substr(e.demo.find('_') + 1); }

// A demo without depth (LIBERO) is annotated on an episode rendered from its states: OUT/KEY/episode.
bool RendersFirst(const BatchArgs& args, const BatchEntry& e) { return args.mode == "annotate" && !e.render_cameras.empty(); }
fs::path RenderedEpisode(const BatchArgs& args, const BatchEntry& e) {
  return fs::absolute(fs::path(args.output) / e.key / "episode").lexically_normal();
}

// For every HDF5 file of the dataset whose demos are all done: OUT/<file key>/tracks.h5 with each demo's tracks as
// group data/<demo> (written once; a rerun keeps it). Returns the files' index entries.
nlohmann::json GatherHdf5Files(const BatchArgs& args, const std::vector<EntryState>& states, bool write) {
  std::map<std::string, std::vector<const EntryState*>> files;
  std::vector<std::string> order;
  for (const EntryState& s : states) {
    if (s.entry.file_key.empty()) continue;
    if (files.find(s.entry.file_key) == files.end()) order.push_back(s.entry.file_key);
    files[s.entry.file_key].push_back(&s);
  }
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& key : order) {
    std::vector<std::pair<std::string, std::string>> groups;
    for (const EntryState* s : files[key]) {
      if (s->status != "done" && s->status != "kept") continue;
      groups.emplace_back("data/" + s->entry.demo, (fs::path(args.output) / s->entry.key / "tracks.h5").string());
    }
    const bool complete = groups.size() == files[key].size();
    const fs::path gathered = fs::path(args.output) / key / "tracks.h5";
    if (write && complete && !fs::exists(gathered)) GatherTracksFiles(groups, gathered.string());
    const std::string episode = files[key].front()->entry.episode;
    list.push_back({{"key", key}, {"input", ParseDemoPath(episode)->file},
                    {"demos", files[key].size()}, {"done", groups.size()},
                    {"tracks", fs::exists(gathered) ? key + "/tracks.h5" : ""}});
  }
  return list;
}

// OUT/index.json: `states` for the entries this run owns (`owned`), the others as OUT holds them now (other shards
// may be running).
void WriteIndex(const BatchArgs& args, const std::vector<EntryState>& states, const std::vector<bool>& owned) {
  nlohmann::json list = nlohmann::json::array();
  int done = 0, failed = 0;
  std::vector<EntryState> now;
  for (size_t i = 0; i < states.size(); ++i) now.push_back(owned[i] ? states[i] : StateOnDisk(args, states[i].entry));
  for (const EntryState& s : now) {
    const bool finished = s.status == "done" || s.status == "kept";
    const std::string episode = RendersFirst(args, s.entry) ? RenderedEpisode(args, s.entry).string() : s.entry.episode;
    nlohmann::json item = {{"key", s.entry.key}, {"episode", episode}, {"source", s.entry.episode}, {"status", s.status},
                           {"error", s.error}, {"seconds", s.seconds}, {"peak_memory_mb", s.peak_memory_mb},
                           {"tracks", finished ? s.entry.key + "/tracks.h5" : ""},
                           {"frames", s.track.value("frames", 0)}, {"points", s.track.value("points", 0)},
                           {"visible_fraction", s.track.value("visible_fraction", 0.0)}};
    list.push_back(item);
    done += finished;
    failed += s.status == "failed";
  }
  WriteFileAtomically((fs::path(args.output) / "index.json").string(),
                      nlohmann::json({{"input", args.input}, {"entries", list}, {"done", done}, {"failed", failed},
                                      {"pending", static_cast<int>(states.size()) - done - failed},
                                      {"files", GatherHdf5Files(args, now, false)}})
                              .dump(2) +
                          "\n");
}

// `p4d simulate render FILE FILE --demo N --cameras … --width W --height H -o OUT/KEY/episode`.
std::vector<std::string> RenderCommand(const BatchArgs& args, const BatchEntry& e) {
  const std::string file = ParseDemoPath(e.episode)->file;
  std::vector<std::string> argv = {"/proc/self/exe", "simulate", "render", file, file, "--demo", DemoNumber(e),
                                   "--cameras"};
  argv.insert(argv.end(), e.render_cameras.begin(), e.render_cameras.end());
  argv.insert(argv.end(), {"--width", std::to_string(e.render_width), "--height", std::to_string(e.render_height), "-o",
                           RenderedEpisode(args, e).string()});
  if (!args.simulate_options.empty()) argv.insert(argv.end(), {"--options", args.simulate_options});
  return argv;
}

// The worker's command line: `p4d annotate EPISODE -o OUT/KEY` (EPISODE rendered first for demos without depth),
// or for replay `p4d simulate tracks FILE FILE --demo N -o OUT/KEY/tracks.h5 --summary OUT/KEY/summary.json`.
std::vector<std::string> WorkerCommand(const BatchArgs& args, const BatchEntry& e) {
  const fs::path out = fs::path(args.output) / e.key;
  std::vector<std::string> argv;
  if (args.mode == "replay") {
    const std::string file = ParseDemoPath(e.episode)->file;
    argv = {"/proc/self/exe", "simulate", "tracks", file, file, "--demo", DemoNumber(e),
            "-o", (out / "tracks.h5").string(), "--summary", (out / "summary.json").string()};
    if (!args.simulate_options.empty()) argv.insert(argv.end(), {"--options", args.simulate_options});
  } else {
    argv = {"/proc/self/exe", "annotate", RendersFirst(args, e) ? RenderedEpisode(args, e).string() : e.episode, "-o",
            out.string()};
    if (!args.annotate_options.empty()) argv.insert(argv.end(), {"--options", args.annotate_options});
  }
  return argv;
}

// Whether this process runs one thread: a child forked from it may then run a command in place (a thread pool
// would not survive the fork).
bool SingleThreaded() {
  std::error_code error;
  int threads = 0;
  for (fs::directory_iterator it("/proc/self/task", error), end; !error && it != end; it.increment(error)) ++threads;
  return !error && threads == 1;
}

// Starts the entry's worker; its output goes to OUT/logs/KEY.log. An annotate worker with nothing to render first
// runs its command line in the forked child itself (cli_common.h's runner; the libraries are loaded and linked
// already, where a start of p4d is ~0.25 s: 4 board-sample entries with one worker 14.1 -> 12.5 s), else the child
// execs this program.
pid_t StartWorker(const BatchArgs& args, const BatchEntry& e) {
  const std::string log = LogPath(args, e).string();
  fs::create_directories(LogPath(args, e).parent_path());
  fs::create_directories(fs::path(args.output) / e.key);
  std::vector<std::string> argv = WorkerCommand(args, e);
  std::vector<std::string> render = RendersFirst(args, e) ? RenderCommand(args, e) : std::vector<std::string>{};
  // This program again (/proc/self/exe), its argv[0] the program's path: the command line the worker records in
  // its outputs (tracks.h5's command_line) names the program, not /proc/self/exe.
  std::string program = ProgramPath();
  const CommandLineRunner runner = GetCommandLineRunner();
  const bool in_place = runner != nullptr && args.mode == "annotate" && render.empty() && SingleThreaded();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  std::FILE* out = std::freopen(log.c_str(), "w", stdout);
  if (out == nullptr || dup2(fileno(stdout), fileno(stderr)) < 0) _exit(1);
  auto exec = [&program](std::vector<std::string>& words) {
    std::vector<char*> c_argv;
    for (std::string& a : words) c_argv.push_back(a.data());
    c_argv[0] = program.data();
    c_argv.push_back(nullptr);
    execv(words[0].c_str(), c_argv.data());
    _exit(1);
  };
  if (!render.empty()) {  // the rendering first, in its own process; the worker's exit status is its failure
    const pid_t child = fork();
    if (child == 0) exec(render);
    int status = 0;
    if (child < 0 || waitpid(child, &status, 0) != child) _exit(1);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) _exit(WIFEXITED(status) ? WEXITSTATUS(status) : 1);
  }
  if (in_place) {
    ForgetOutputRunInChild();  // the batch's own run stays the parent's
    std::vector<char*> c_argv;
    for (std::string& a : argv) c_argv.push_back(a.data());
    c_argv[0] = program.data();
    const int code = runner(static_cast<int>(c_argv.size()), c_argv.data());
    // The command has committed or removed its outputs (its OutputRun is gone). A forked child ends without the
    // parent's exit handlers and static destructors: they are the batch's to run, and running them here touched
    // pages of every library (~15 MB more at a worker's end, its peak memory).
    std::fflush(nullptr);
    _exit(code);
  }
  exec(argv);
  return pid;
}

// What a finished worker left: its status, the last error line of its log as the error, annotate's track summary.
void Finish(const BatchArgs& args, int wait_status, EntryState* s) {
  const bool ok = WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
  s->error.clear();  // an earlier attempt's error (a rerun of a failed or killed entry) is not this one's
  if (ok && fs::exists(SummaryPath(args, s->entry))) {
    s->status = "done";
    s->track = TrackSummary(SummaryPath(args, s->entry));
    return;
  }
  s->status = "failed";
  std::istringstream log(ReadFileToString(LogPath(args, s->entry).string()));
  for (std::string line; std::getline(log, line);) {
    if (line.find("error") != std::string::npos) s->error = line;
  }
  if (s->error.empty()) {
    s->error = WIFSIGNALED(wait_status) ? fmt::format("killed by signal {}", WTERMSIG(wait_status))
                                        : fmt::format("exit {}", WEXITSTATUS(wait_status));
  }
}

// One line per finished entry: where the dataset stands and, from this run's pace, when it will be done.
void ReportProgress(const EntryState& s, int finished, int total, int left, double elapsed_s, int run_here) {
  const double eta_s = run_here > 0 ? elapsed_s / run_here * left : 0;
  Log("batch", fmt::format("[{}/{}] {} {} in {:.1f} s; {} left, elapsed {:.0f} s, ETA {:.0f} s", finished, total,
                           s.entry.key, s.status, s.seconds, left, elapsed_s, eta_s));
}

// Runs the pending entries among `mine` (indices into `states`), --jobs at once. Returns the failures.
int RunEntries(const BatchArgs& args, const std::vector<size_t>& mine, const std::vector<bool>& owned,
               std::vector<EntryState>* states) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  std::map<pid_t, std::pair<size_t, Clock::time_point>> running;
  int failures = 0, finished = 0, run_here = 0, left = 0;
  for (size_t i : mine) left += (*states)[i].status != "kept";
  finished = static_cast<int>(mine.size()) - left;
  auto stop = [&] { return args.max_failures >= 0 && failures > args.max_failures; };
  size_t next = 0;
  while (next < mine.size() || !running.empty()) {
    while (next < mine.size() && static_cast<int>(running.size()) < args.jobs && !stop()) {
      const size_t i = mine[next++];
      if ((*states)[i].status != "kept") running[StartWorker(args, (*states)[i].entry)] = {i, Clock::now()};
    }
    if (running.empty()) break;
    int wait_status = 0;
    rusage usage{};
    const pid_t pid = wait4(-1, &wait_status, 0, &usage);
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    EntryState& s = (*states)[it->second.first];
    s.seconds = std::chrono::duration<double>(Clock::now() - it->second.second).count();
    s.peak_memory_mb = static_cast<double>(usage.ru_maxrss) / kKilobytesPerMegabyte;
    Finish(args, wait_status, &s);
    WriteRecord(args, s);
    failures += s.status == "failed";
    running.erase(it);
    WriteIndex(args, *states, owned);
    ReportProgress(s, ++finished, static_cast<int>(mine.size()), --left,
                   std::chrono::duration<double>(Clock::now() - start).count(), ++run_here);
  }
  if (stop()) Log("batch", "stopped starting entries after --max-failures");
  return failures;
}

// The --annotate-options file as p4d annotate reads it (unknown keys, values of the wrong type): checked once
// before any entry runs, so that a bad file is one exit 2, not a failure of every entry. p4d reads its options file
// before handling --help, so `p4d --options FILE annotate --help` reports the file's errors and does nothing else.
void CheckAnnotateOptionsFile(const std::string& path) {
  if (path.empty()) return;
  const std::string command = ShellQuote(ProgramPath()) + " --options " +
                              ShellQuote(path) + " annotate --help 2>&1 >/dev/null";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw InputError(path, "--annotate-options", "a file p4d annotate can read", "no reader");
  std::string reply;
  char buffer[1024];
  while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) reply += buffer;
  const int status = pclose(pipe);
  if (status != 0) {
    static const std::string kPrefix = "p4d: error: ";
    std::string message = reply.substr(0, reply.find('\n'));
    if (message.rfind(kPrefix, 0) == 0) message = message.substr(kPrefix.size());
    throw InputError(message.empty() ? path + ": --annotate-options: expected options of p4d annotate" : message);
  }
}

// OUT remembers the options its entries were made with: a rerun with the same ones completes it, other ones are
// refused (annotate would refuse each entry) rather than mixing outputs.
void CheckOptionsMarker(const BatchArgs& args, bool create) {
  std::string options = args.annotate_options.empty() ? "" : ReadFileToString(args.annotate_options);
  const std::string simulate = args.simulate_options.empty() ? "" : ReadFileToString(args.simulate_options);
  if (args.mode == "replay") {
    options = "mode replay\n" + simulate;
  } else if (!simulate.empty()) {  // demos rendered first: their render options too (absent: as before)
    options += "\nsimulate options\n" + simulate;
  }
  const fs::path marker = fs::path(args.output) / ".p4d_batch";
  if (fs::exists(marker) && ReadFileToString(marker.string()) != options) {
    throw InputError(marker.string(), "options", "the annotate options of this run (remove OUT or choose another)",
                     "those of an earlier run");
  }
  if (!create) return;
  fs::create_directories(fs::path(args.output) / "logs");
  if (!fs::exists(marker)) WriteFileAtomically(marker.string(), options);
}

// Writes OUT/slurm/array.sh and merge.sh and submits them (the merge after the array, whatever its tasks' states);
// with --slurm-dry-run prints them instead and writes nothing.
void SubmitSlurm(const BatchArgs& args, size_t num_entries) {
  if (args.slurm_shards < 1) throw InputError("batch", "--slurm-shards", "at least 1", std::to_string(args.slurm_shards));
  if (args.slurm_cpus_per_task < 1) {
    throw InputError("batch", "--slurm-cpus-per-task", "at least 1", std::to_string(args.slurm_cpus_per_task));
  }
  SlurmJob job;
  job.p4d = ProgramPath();
  job.input = fs::absolute(args.input).lexically_normal().string();
  job.output = fs::absolute(args.output).lexically_normal().string();
  if (!args.annotate_options.empty()) {
    job.batch_flags = {"--annotate-options", fs::absolute(args.annotate_options).lexically_normal().string()};
  }
  if (args.mode != "annotate") job.batch_flags.insert(job.batch_flags.end(), {"--mode", args.mode});
  if (!args.simulate_options.empty()) {
    job.batch_flags.insert(job.batch_flags.end(),
                           {"--simulate-options", fs::absolute(args.simulate_options).lexically_normal().string()});
  }
  if (args.max_failures >= 0) job.batch_flags.insert(job.batch_flags.end(), {"--max-failures", std::to_string(args.max_failures)});
  job.shards = std::min<int>(args.slurm_shards, static_cast<int>(num_entries));
  job.cpus_per_task = args.slurm_cpus_per_task;
  job.partition = args.slurm_partition;
  job.time_limit = args.slurm_time;
  job.memory = args.slurm_memory;
  const SlurmScripts scripts = MakeSlurmScripts(job);
  if (args.slurm_dry_run) {
    std::fputs(fmt::format("# {}/slurm/array.sh\n{}\n# {}/slurm/merge.sh\n{}", job.output, scripts.array, job.output,
                           scripts.merge)
                   .c_str(),
               stdout);
    return;
  }
  CheckOptionsMarker(args, true);
  const fs::path folder = fs::path(job.output) / "slurm";
  fs::create_directories(folder);
  WriteFileAtomically((folder / "array.sh").string(), scripts.array);
  WriteFileAtomically((folder / "merge.sh").string(), scripts.merge);
  auto submit = [&](const std::string& flags, const fs::path& script) {
    const std::string command = ShellQuote(args.sbatch) + " --parsable " + flags + ShellQuote(script.string());
    std::FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) throw InputError("batch", "--sbatch", "a runnable sbatch", "'" + args.sbatch + "'");
    char buffer[256] = {};
    const std::string reply = std::fgets(buffer, sizeof(buffer), pipe) ? buffer : "";
    const int rc = pclose(pipe);
    const std::string id = reply.substr(0, reply.find_first_of(";\n"));
    if (rc != 0 || id.empty()) {
      throw InputError(script.string(), "sbatch", "a job id from sbatch --parsable", fmt::format("exit {}", rc));
    }
    return id;
  };
  const std::string array_id = submit("", folder / "array.sh");
  const std::string merge_id = submit("--dependency=afterany:" + array_id + " ", folder / "merge.sh");
  std::fputs(fmt::format("{} {}\n", array_id, merge_id).c_str(), stdout);
  Log("batch", fmt::format("submitted {} shards as job array {}, merge job {} (index: {}/index.json)", job.shards,
                           array_id, merge_id, job.output));
}

void RunBatchCommand(const BatchArgs& args) {
  if (args.jobs < 1) throw InputError("batch", "--jobs", "at least 1", std::to_string(args.jobs));
  const Shard shard = args.shard.empty() ? Shard{} : ParseShard(args.shard, "--shard");
  const std::vector<BatchEntry> entries = ReadBatchEntries(args.input);
  if (args.mode != "annotate" && args.mode != "replay") {
    throw InputError("batch", "--mode", "annotate or replay", "'" + args.mode + "'");
  }
  for (const BatchEntry& e : entries) {
    if (args.mode == "replay" && e.demo.empty()) {
      throw InputError(e.episode, "--mode replay", "a demo of an HDF5 file (replay needs its model and states)",
                       "an episode folder");
    }
  }
  std::vector<std::string> inputs = {args.input};
  for (const BatchEntry& e : entries) {
    const std::optional<DemoPath> demo = ParseDemoPath(e.episode);
    inputs.push_back(demo ? demo->file : e.episode);
  }
  CheckOutputFolder("-o", args.output, inputs);
  CheckAnnotateOptionsFile(args.annotate_options);
  if (args.slurm || args.slurm_dry_run) return SubmitSlurm(args, entries.size());
  CheckOptionsMarker(args, true);
  std::vector<EntryState> states;
  for (const BatchEntry& e : entries) states.push_back(StateOnDisk(args, e));
  const std::vector<size_t> mine = args.merge ? std::vector<size_t>{} : ShardEntries(entries.size(), shard);
  std::vector<bool> owned(entries.size(), args.merge);
  for (size_t i : mine) {
    owned[i] = true;
    if (states[i].status == "done") states[i].status = "kept";
  }
  WriteIndex(args, states, owned);
  const int failures = RunEntries(args, mine, owned, &states);
  if (args.shard.empty()) {  // a shard sees only its own entries: the merge gathers
    for (size_t i = 0; i < states.size(); ++i) {
      if (!owned[i]) states[i] = StateOnDisk(args, states[i].entry);
    }
    GatherHdf5Files(args, states, true);
    WriteIndex(args, states, std::vector<bool>(states.size(), true));
  }
  int done = 0, failed = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    if (!owned[i]) continue;
    done += states[i].status == "done" || states[i].status == "kept";
    failed += states[i].status == "failed";
  }
  const int total = static_cast<int>(args.merge ? entries.size() : mine.size());
  Log("batch", fmt::format("{} of {} entries done, {} failed{}; index: {}", done, total, failed,
                           args.shard.empty() ? "" : " (shard " + args.shard + ")",
                           (fs::path(args.output) / "index.json").string()));
  if (failures > 0 || failed > 0) std::exit(kSomeFailedExitCode);
}

}  // namespace

void AddBatchCommand(CLI::App* app) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* sub = app->add_subcommand(
      "batch", "p4d annotate over a dataset (a folder of episodes, a CSV or YAML manifest, a robomimic HDF5 file): one "
               "worker process per entry, resumable, shards, Slurm arrays; failures recorded in OUT/index.json (exit 3 "
               "when some failed)");
  sub->add_option("INPUT", args->input, "A folder of episode folders, a .csv or .yaml manifest, or an HDF5 file")
      ->required();
  sub->add_option("-o,--output", args->output, "Output folder: OUT/<key>/ per entry, OUT/index.json, OUT/logs/")
      ->required();
  sub->add_option("--jobs", args->jobs, "Worker processes at once, >= 1")->capture_default_str();
  sub->add_option("--max-failures", args->max_failures,
                  "Stop starting entries after more than this many failures (-1 = never)")
      ->capture_default_str();
  sub->add_option("--annotate-options", args->annotate_options,
                  "Options file for every entry's p4d annotate (TOML/INI with an [annotate] section)");
  sub->add_option("--mode", args->mode,
                  "annotate (the real pipeline on each episode) or replay (ground truth of simulated HDF5 demos by "
                  "p4d simulate tracks, from their model_file and states)")
      ->capture_default_str();
  sub->add_option("--simulate-options", args->simulate_options,
                  "Options file for the simulation steps: p4d simulate tracks of --mode replay ([simulate.tracks]), "
                  "p4d simulate render of demos without depth ([simulate.render]; e.g. asset-roots)");
  sub->add_option("--shard", args->shard, "Run only shard i of n (i/n, 0 <= i < n): every n-th entry from the i-th");
  sub->add_flag("--merge", args->merge, "Run nothing: write OUT/index.json from what every shard left");
  sub->add_flag("--slurm", args->slurm, "Submit the shards as a Slurm job array and a merge job after it");
  sub->add_flag("--slurm-dry-run", args->slurm_dry_run, "Print the Slurm scripts --slurm would submit; write nothing");
  sub->add_option("--slurm-shards", args->slurm_shards, "Array tasks (shards), >= 1 (at most one per entry)")
      ->capture_default_str();
  sub->add_option("--slurm-cpus-per-task", args->slurm_cpus_per_task,
                  "CPUs per array task, >= 1; also its worker processes (--jobs)")
      ->capture_default_str();
  sub->add_option("--slurm-partition", args->slurm_partition, "Partition (empty = the cluster's default)");
  sub->add_option("--slurm-time", args->slurm_time, "Time limit per task, e.g. 04:00:00 (empty = the partition's)");
  sub->add_option("--slurm-mem", args->slurm_memory, "Memory per task, e.g. 8G (empty = the partition's default)");
  sub->add_option("--sbatch", args->sbatch, "The sbatch command")->capture_default_str();
  sub->callback([args] { RunBatchCommand(*args); });
}

}  // namespace p4d::cli
