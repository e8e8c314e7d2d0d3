// What `p4d batch` works on and how it spreads the work: the entries of a dataset (a folder of episodes, a CSV or
// YAML manifest, robomimic HDF5 files with all or listed demos), deterministic shards of them, and the Slurm job
// scripts that run the shards as an array followed by a merge. No process handling here (annotate/batch_command.cc).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace p4d::cli {

struct BatchEntry {
  // Where the entry's outputs go under OUT: "<key>/" for an episode folder, "<file key>/demo_N/" for a demo of an
  // HDF5 file. Letters, digits, '_', '.', '-' per path part.
  std::string key;
  // The episode: a folder (P4D or TUM layout), or "FILE.hdf5#demo_N" for a demo of a robomimic HDF5 file.
  std::string episode;
  // HDF5 demos: the key of their file, whose demos' tracks are gathered in OUT/<file key>/tracks.h5 under
  // data/demo_N/ (the key robomimic trainers use); empty for episode folders.
  std::string file_key;
  // HDF5 demos: "demo_N"; empty for episode folders.
  std::string demo;
  // HDF5 demos with images but no depth (LIBERO): the model cameras and resolution to render the demo at from its
  // model_file and states (p4d simulate render) before annotating; empty when the file has depth (robomimic).
  std::vector<std::string> render_cameras;
  int render_width = 0;
  int render_height = 0;
};

// The entries of INPUT, in a deterministic order:
//  - a folder: every episode folder directly under it (rig.yaml, or TUM's rgb.txt and depth.txt), sorted by name;
//  - a CSV manifest (.csv): rows "path[,key[,demos]]" ('#' comments, a "path,..." header allowed), demos a
//    space-separated list of demo numbers for HDF5 files (all when empty);
//  - a YAML manifest (.yaml, .yml): `entries:` a list of {path, key (optional), demos (optional list of numbers)};
//  - a robomimic HDF5 file (.hdf5, .h5): all its demos.
// Relative paths are taken from the manifest's folder; a key defaults to the path's last name (without .hdf5/.h5 for
// files). Throws InputError naming the manifest and line or field for a bad key, a key twice, a path that is
// neither an episode folder nor an HDF5 file, a demo the file does not have, or no entries.
std::vector<BatchEntry> ReadBatchEntries(const std::string& input);

// How a demo of an HDF5 file is annotated: straight from the file when it has depth (`<cam>_depth` and camera_info),
// else — images only (LIBERO's `<cam>_rgb`, robomimic's `<cam>_image`) with model_file and states — rendered at the
// images' cameras (the obs key's prefix, or robot0_<prefix>, as a camera of the model) and resolution. Sets the
// entry's render fields; throws InputError naming the dataset for images of another size or a camera the model lacks.
void PlanHdf5Demo(const std::string& path, BatchEntry* entry);

// The demos of a robomimic HDF5 file ("demo_N" groups under data/), sorted by N. Throws InputError naming the file
// when it is no HDF5 file or has no data/demo_N group.
std::vector<std::string> ListHdf5Demos(const std::string& path);

// Shard `index` of `count` (0 <= index < count): every count-th entry starting at `index`, so shards differ in size
// by at most one entry and the split depends only on the entry order.
struct Shard {
  int index = 0;
  int count = 1;
};

// Parses "i/n" (0 <= i < n). Throws InputError naming `flag` otherwise.
Shard ParseShard(const std::string& text, const std::string& flag);

// The entry indices of `shard` among `num_entries` entries, ascending.
std::vector<size_t> ShardEntries(size_t num_entries, const Shard& shard);

// A Slurm submission of a batch: an array of `shards` tasks each running `p4d batch ... --shard i/n`, then a merge
// job (after all of them, whatever their state) writing OUT/index.json.
struct SlurmJob {
  std::string p4d;       // absolute path of the p4d executable
  std::string input;     // absolute path of INPUT
  std::string output;    // absolute path of OUT
  std::vector<std::string> batch_flags;  // further flags every task passes on (--annotate-options F, --mode ...)
  int shards = 1;              // array tasks, >= 1
  int cpus_per_task = 1;       // --cpus-per-task, also each task's --jobs
  std::string partition;       // --partition, empty = the cluster's default
  std::string time_limit;      // --time, e.g. "04:00:00", empty = the partition's default
  std::string memory;          // --mem per task, e.g. "8G", empty = the partition's default
};

struct SlurmScripts {
  std::string array;  // the job-array script
  std::string merge;  // the merge job's script
};

SlurmScripts MakeSlurmScripts(const SlurmJob& job);

// Quotes `word` for a POSIX shell ('...' with embedded quotes escaped).
std::string ShellQuote(const std::string& word);

}  // namespace p4d::cli
