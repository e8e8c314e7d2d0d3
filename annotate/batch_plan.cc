#include "annotate/batch_plan.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>

#include <H5Cpp.h>
#include <fmt/core.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/yaml_fields.h"
#include "geometry/rosbag/rosbag_import.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

bool IsEpisodeFolder(const fs::path& folder) {
  return fs::exists(folder / "rig.yaml") || (fs::exists(folder / "rgb.txt") && fs::exists(folder / "depth.txt"));
}

// A ROS 1 bag or a ROS 2 recording (a rosbag2 folder, .mcap, .db3): an episode read straight from the bag
// (geometry/rosbag/rosbag_import.h).
// A split of a rosbag2 folder (a file beside metadata.yaml) is part of that recording, not one of its own.
bool IsBagFile(const fs::path& path) {
  if (path.extension() == ".bag") return fs::is_regular_file(path);
  if (!IsRos2Recording(path.string()) || !fs::exists(path) || fs::exists(path / "rig.yaml")) return false;
  return fs::is_directory(path) || !fs::exists(path.parent_path() / "metadata.yaml");
}

bool IsHdf5File(const fs::path& path) {
  const std::string extension = path.extension().string();
  return (extension == ".hdf5" || extension == ".h5") && fs::is_regular_file(path);
}

void CheckKey(const std::string& where, const std::string& key) {
  static const std::regex kKey("[A-Za-z0-9_][A-Za-z0-9_.-]*");
  if (!std::regex_match(key, kKey)) {
    throw InputError(where, "key", "a folder name of letters, digits, '_', '.', '-' (not starting with '.')",
                     "'" + key + "'");
  }
}

// One manifest row or folder: an episode folder, or an HDF5 file with all (`demos` empty) or the listed demos.
struct Source {
  std::string where;  // "<manifest>: line N" or "<manifest>: entries[N]", for errors
  fs::path path;
  std::string key;  // empty: from the path
  std::vector<int> demos;
};

void AppendSource(const Source& source, std::vector<BatchEntry>* entries) {
  const fs::path path = source.path.lexically_normal();
  const bool hdf5 = IsHdf5File(path);
  if (!hdf5 && !IsEpisodeFolder(path) && !IsBagFile(path)) {
    throw InputError(source.where, "path", "an episode folder, a ROS bag or a robomimic HDF5 file",
                     "'" + path.string() + "'");
  }
  std::string key = source.key;
  if (key.empty()) key = hdf5 || IsBagFile(path) ? path.stem().string() : path.filename().string();
  CheckKey(source.where, key);
  if (!hdf5) {
    if (!source.demos.empty()) throw InputError(source.where, "demos", "demos only for HDF5 files", "an episode folder");
    BatchEntry entry;
    entry.key = key;
    entry.episode = path.string();
    entries->push_back(std::move(entry));
    return;
  }
  const std::vector<std::string> demos = ListHdf5Demos(path.string());
  std::vector<std::string> chosen;
  if (source.demos.empty()) chosen = demos;
  for (int number : source.demos) {
    const std::string demo = "demo_" + std::to_string(number);
    if (std::find(demos.begin(), demos.end(), demo) == demos.end()) {
      throw InputError(source.where, "demos", "demos of " + path.string(), "'" + demo + "' (not in the file)");
    }
    chosen.push_back(demo);
  }
  for (const std::string& demo : chosen) {
    BatchEntry entry{key + "/" + demo, path.string() + "#" + demo, key, demo, {}, 0, 0};
    PlanHdf5Demo(path.string(), &entry);
    entries->push_back(entry);
  }
}

std::vector<int> ParseDemoNumbers(const std::string& where, const std::string& text) {
  std::vector<int> numbers;
  std::istringstream words(text);
  std::string word;
  static const std::regex kNumber("[0-9]{1,9}");  // fits an int
  while (words >> word) {
    if (!std::regex_match(word, kNumber)) throw InputError(where, "demos", "demo numbers", "'" + word + "'");
    numbers.push_back(std::stoi(word));
  }
  return numbers;
}

std::vector<Source> ReadCsvManifest(const fs::path& manifest) {
  std::vector<Source> sources;
  std::istringstream lines(ReadFileToString(manifest.string()));
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    if (line.empty() || line[0] == '#' || line.rfind("path", 0) == 0) continue;
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    Source source{manifest.string() + ": line " + std::to_string(number), cells[0], cells.size() > 1 ? cells[1] : "",
                  {}};
    if (cells.size() > 2) source.demos = ParseDemoNumbers(source.where, cells[2]);
    if (cells.size() > 3) throw InputError(source.where, "columns", "path[,key[,demos]]", std::to_string(cells.size()));
    sources.push_back(source);
  }
  return sources;
}

std::vector<Source> ReadYamlManifest(const fs::path& manifest) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(manifest.string());
  } catch (const YAML::Exception& error) {
    throw InputError(manifest.string(), "YAML", "a YAML manifest", error.msg);
  }
  const Fields fields(manifest.string(), "");
  const YAML::Node list = fields.Require(root, "entries");
  if (!list.IsSequence()) throw InputError(manifest.string(), "entries", "a list", Describe(list));
  std::vector<Source> sources;
  for (size_t i = 0; i < list.size(); ++i) {
    const Fields entry(manifest.string(), "entries[" + std::to_string(i) + "]");
    Source source{manifest.string() + ": " + entry.Name(""), entry.Get<std::string>(list[i], "path", "a path"), "", {}};
    source.where.pop_back();  // the trailing '.' of the empty field name
    if (list[i]["key"]) source.key = entry.Get<std::string>(list[i], "key", "a key");
    if (list[i]["demos"]) {
      const YAML::Node demos = list[i]["demos"];
      if (!demos.IsSequence()) throw InputError(manifest.string(), entry.Name("demos"), "a list of demo numbers", Describe(demos));
      for (const YAML::Node& demo : demos) source.demos.push_back(entry.As<int>(demo, "demos", "a demo number"));
    }
    sources.push_back(source);
  }
  return sources;
}

// The model camera an image observation `prefix` (agentview of agentview_rgb) comes from: a camera named so in the
// model's MJCF, or robot0_<prefix> (robosuite names the wrist camera robot0_eye_in_hand); empty when neither.
std::string ModelCamera(const std::string& xml, const std::string& prefix) {
  for (const std::string& name : {prefix, "robot0_" + prefix}) {
    const std::regex camera("<camera[^>]*\\sname=\"" + name + "\"");
    if (std::regex_search(xml, camera)) return name;
  }
  return "";
}

}  // namespace

void PlanHdf5Demo(const std::string& path, BatchEntry* entry) {
  H5::Exception::dontPrint();
  try {
    const H5::H5File file(path, H5F_ACC_RDONLY);
    const std::string group = "data/" + entry->demo;
    const H5::Group demo = file.openGroup(group);
    if (demo.attrExists("camera_info") || !demo.attrExists("model_file") || !file.nameExists(group + "/states") ||
        !file.nameExists(group + "/obs")) {
      return;  // read straight from the file (or refused there, naming what is missing)
    }
    const H5::Group obs = file.openGroup(group + "/obs");
    std::string xml;
    const H5::Attribute model = demo.openAttribute("model_file");
    model.read(model.getStrType(), xml);
    static const std::regex kImage("(.+)_(rgb|image)");
    for (hsize_t i = 0; i < obs.getNumObjs(); ++i) {
      const std::string name = obs.getObjnameByIdx(i);
      std::smatch match;
      if (!std::regex_match(name, match, kImage)) continue;
      if (obs.nameExists(match[1].str() + "_depth")) return;  // depth in the file: no rendering
      const H5::DataSpace space = obs.openDataSet(name).getSpace();
      hsize_t dims[4] = {0, 0, 0, 0};
      if (space.getSimpleExtentNdims() != 4) continue;
      space.getSimpleExtentDims(dims);
      const std::string camera = ModelCamera(xml, match[1].str());
      if (camera.empty()) {
        throw InputError(path, group + "/obs/" + name, "images of a camera of the demo's model (" + match[1].str() +
                         " or robot0_" + match[1].str() + ")", "no such camera in model_file");
      }
      if (!entry->render_cameras.empty() &&
          (static_cast<int>(dims[2]) != entry->render_width || static_cast<int>(dims[1]) != entry->render_height)) {
        throw InputError(path, group + "/obs/" + name,
                         fmt::format("{}x{} images like the demo's other cameras", entry->render_width, entry->render_height),
                         fmt::format("{}x{}", dims[2], dims[1]));
      }
      entry->render_cameras.push_back(camera);
      entry->render_width = static_cast<int>(dims[2]);
      entry->render_height = static_cast<int>(dims[1]);
    }
  } catch (const H5::Exception& error) {
    throw InputError(path, entry->demo, "a readable demo", error.getDetailMsg());
  }
}

std::vector<std::string> ListHdf5Demos(const std::string& path) {
  std::vector<std::pair<int, std::string>> demos;
  H5::Exception::dontPrint();
  try {
    H5::H5File file(path, H5F_ACC_RDONLY);
    if (file.nameExists("data")) {
      const H5::Group data = file.openGroup("data");
      static const std::regex kDemo("demo_([0-9]{1,9})");  // fits an int
      for (hsize_t i = 0; i < data.getNumObjs(); ++i) {
        const std::string name = data.getObjnameByIdx(i);
        std::smatch match;
        if (std::regex_match(name, match, kDemo) && data.getObjTypeByIdx(i) == H5G_GROUP) {
          demos.emplace_back(std::stoi(match[1]), name);
        }
      }
    }
  } catch (const H5::Exception& error) {
    throw InputError(path, "HDF5", "a readable HDF5 file", error.getDetailMsg());
  }
  if (demos.empty()) throw InputError(path, "data", "robomimic demo groups data/demo_N", "none");
  std::sort(demos.begin(), demos.end());
  std::vector<std::string> names;
  for (const auto& demo : demos) names.push_back(demo.second);
  return names;
}

std::vector<BatchEntry> ReadBatchEntries(const std::string& input) {
  const fs::path in(input);
  std::vector<Source> sources;
  if (fs::is_directory(in)) {
    for (const fs::directory_entry& d : fs::directory_iterator(in)) {
      if ((d.is_directory() && IsEpisodeFolder(d.path())) || IsBagFile(d.path())) sources.push_back({input, d.path(), "", {}});
    }
    std::sort(sources.begin(), sources.end(), [](const Source& a, const Source& b) { return a.path < b.path; });
    if (sources.empty()) {
      throw InputError(input, "folder", "episode folders (with rig.yaml, or TUM's rgb.txt and depth.txt) or .bag files",
                       "none");
    }
  } else if (!fs::exists(in)) {
    throw InputError(input, "input", "a folder of episodes, a .csv or .yaml manifest or an HDF5 file", "no such file");
  } else if (IsHdf5File(in)) {
    sources.push_back({input, in, "", {}});
  } else if (in.extension() == ".csv" || in.extension() == ".yaml" || in.extension() == ".yml") {
    sources = in.extension() == ".csv" ? ReadCsvManifest(in) : ReadYamlManifest(in);
    for (Source& source : sources) {
      if (source.path.is_relative()) source.path = in.parent_path() / source.path;
    }
  } else {
    throw InputError(input, "input", "a folder of episodes, a .csv or .yaml manifest or an HDF5 file", "another file");
  }
  std::vector<BatchEntry> entries;
  for (const Source& source : sources) AppendSource(source, &entries);
  if (entries.empty()) throw InputError(input, "entries", "at least one entry", "none");
  std::map<std::string, int> seen;
  for (const BatchEntry& e : entries) {
    if (++seen[e.key] > 1) throw InputError(input, "key", "one entry per key", "'" + e.key + "' twice");
  }
  return entries;
}

Shard ParseShard(const std::string& text, const std::string& flag) {
  static const std::regex kShard("([0-9]{1,9})/([0-9]{1,9})");  // each fits an int
  std::smatch match;
  if (std::regex_match(text, match, kShard)) {
    const Shard shard{std::stoi(match[1]), std::stoi(match[2])};
    if (shard.count >= 1 && shard.index < shard.count) return shard;
  }
  throw InputError("batch", flag, "i/n with 0 <= i < n", "'" + text + "'");
}

std::vector<size_t> ShardEntries(size_t num_entries, const Shard& shard) {
  std::vector<size_t> indices;
  for (size_t i = static_cast<size_t>(shard.index); i < num_entries; i += static_cast<size_t>(shard.count)) {
    indices.push_back(i);
  }
  return indices;
}

std::string ShellQuote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

SlurmScripts MakeSlurmScripts(const SlurmJob& job) {
  std::string common;
  if (!job.partition.empty()) common += "#SBATCH --partition=" + job.partition + "\n";
  if (!job.time_limit.empty()) common += "#SBATCH --time=" + job.time_limit + "\n";
  const std::string logs = (fs::path(job.output) / "logs").string();
  std::string batch = ShellQuote(job.p4d) + " batch " + ShellQuote(job.input) + " -o " + ShellQuote(job.output);
  for (const std::string& flag : job.batch_flags) batch += " " + ShellQuote(flag);
  SlurmScripts scripts;
  scripts.array = "#!/bin/bash\n"
                  "# p4d batch: one shard of the dataset per array task (written by p4d batch --slurm)\n"
                  "#SBATCH --job-name=p4d-batch\n" +
                  fmt::format("#SBATCH --array=0-{}\n", job.shards - 1) +
                  fmt::format("#SBATCH --cpus-per-task={}\n", job.cpus_per_task) +
                  (job.memory.empty() ? "" : "#SBATCH --mem=" + job.memory + "\n") + common +
                  "#SBATCH --output=" + logs + "/slurm-%A_%a.out\n" +
                  fmt::format("exec {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --jobs {}\n", batch, job.shards,
                              job.cpus_per_task);
  scripts.merge = "#!/bin/bash\n"
                  "# p4d batch: the dataset index and summary after every shard (written by p4d batch --slurm)\n"
                  "#SBATCH --job-name=p4d-merge\n"
                  "#SBATCH --cpus-per-task=1\n" +
                  common + "#SBATCH --output=" + logs + "/slurm-merge-%j.out\n" + "exec " + batch + " --merge\n";
  return scripts;
}

}  // namespace p4d::cli
