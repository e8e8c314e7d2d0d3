#include "annotate/batch_plan.h"

#include <filesystem>
#include <fstream>

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test_util.h"

namespace p4d::cli {
namespace {
namespace fs = std::filesystem;

void MakeEpisode(const fs::path& folder) {
  fs::create_directories(folder);
  std::ofstream(folder / "rig.yaml") << "cameras: []\n";
}

void MakeDemoFile(const fs::path& path, const std::vector<int>& demos) {
  H5::H5File file(path.string(), H5F_ACC_TRUNC);
  H5::Group data = file.createGroup("data");
  for (int d : demos) data.createGroup("demo_" + std::to_string(d));
  data.createGroup("mask");  // robomimic's filter-key group: not a demo
}

std::vector<std::string> Keys(const std::vector<BatchEntry>& entries) {
  std::vector<std::string> keys;
  for (const BatchEntry& e : entries) keys.push_back(e.key);
  return keys;
}

TEST(BatchPlanTest, FolderEntriesSortedAndOnlyEpisodes) {
  const fs::path dir = testing::TempDir();
  MakeEpisode(dir / "b");
  MakeEpisode(dir / "a");
  fs::create_directories(dir / "not_an_episode");
  const std::vector<BatchEntry> entries = ReadBatchEntries(dir.string());
  EXPECT_EQ(Keys(entries), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(entries[0].episode, (dir / "a").string());
  EXPECT_TRUE(entries[0].file_key.empty());
}

TEST(BatchPlanTest, Hdf5DemosSortedByNumberAndListedInManifests) {
  const fs::path dir = testing::TempDir();
  MakeDemoFile(dir / "lift.hdf5", {10, 2, 0});
  MakeEpisode(dir / "ep");
  EXPECT_EQ(ListHdf5Demos((dir / "lift.hdf5").string()), (std::vector<std::string>{"demo_0", "demo_2", "demo_10"}));
  const std::vector<BatchEntry> all = ReadBatchEntries((dir / "lift.hdf5").string());
  EXPECT_EQ(Keys(all), (std::vector<std::string>{"lift/demo_0", "lift/demo_2", "lift/demo_10"}));
  EXPECT_EQ(all[1].episode, (dir / "lift.hdf5").string() + "#demo_2");
  EXPECT_EQ(all[1].file_key, "lift");
  EXPECT_EQ(all[1].demo, "demo_2");

  std::ofstream(dir / "list.csv") << "path,key,demos\n# comment\nep,first\nlift.hdf5,l,10 2\n";
  EXPECT_EQ(Keys(ReadBatchEntries((dir / "list.csv").string())),
            (std::vector<std::string>{"first", "l/demo_10", "l/demo_2"}));
  std::ofstream(dir / "list.yaml") << "entries:\n  - path: ep\n  - path: lift.hdf5\n    demos: [2]\n";
  EXPECT_EQ(Keys(ReadBatchEntries((dir / "list.yaml").string())), (std::vector<std::string>{"ep", "lift/demo_2"}));
}

TEST(BatchPlanTest, BadManifestsNameTheLineOrField) {
  const fs::path dir = testing::TempDir();
  MakeDemoFile(dir / "lift.hdf5", {0});
  MakeEpisode(dir / "ep");
  auto error_of = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    try {
      ReadBatchEntries((dir / name).string());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("a.csv", "lift.hdf5,,3\n").find("line 1: demos: expected demos of"), std::string::npos);
  EXPECT_NE(error_of("b.csv", "ep,../x\n").find("key: expected a folder name"), std::string::npos);
  EXPECT_NE(error_of("c.csv", "ep,a\nep,a\n").find("'a' twice"), std::string::npos);
  EXPECT_NE(error_of("d.csv", "nothing_here\n").find("line 1: path: expected an episode folder or a robomimic"),
            std::string::npos);
  EXPECT_NE(error_of("e.yaml", "entries:\n  - key: x\n").find("entries[0].path"), std::string::npos);
  EXPECT_NE(error_of("f.yaml", "entries:\n  - path: ep\n    demos: [1]\n").find("demos only for HDF5"),
            std::string::npos);
  EXPECT_NE(error_of("g.csv", "lift.hdf5,,x\n").find("demos: expected demo numbers, found 'x'"), std::string::npos);
}

TEST(BatchPlanTest, ShardsPartitionTheEntriesEvenly) {
  std::vector<int> seen(10, 0);
  for (int i = 0; i < 4; ++i) {
    const std::vector<size_t> shard = ShardEntries(10, {i, 4});
    EXPECT_GE(shard.size(), 2u);
    EXPECT_LE(shard.size(), 3u);
    for (size_t e : shard) ++seen[e];
  }
  EXPECT_EQ(seen, std::vector<int>(10, 1));
  EXPECT_EQ(ShardEntries(3, {0, 1}), (std::vector<size_t>{0, 1, 2}));
  EXPECT_EQ(ParseShard("2/4", "--shard").index, 2);
  EXPECT_THROW(ParseShard("4/4", "--shard"), InputError);
  EXPECT_THROW(ParseShard("1", "--shard"), InputError);
}

TEST(BatchPlanTest, SlurmScriptsRunTheShardsThenMerge) {
  SlurmJob job{"/opt/p4d", "/data/in put", "/out", {"--annotate-options", "/o.ini"}, 4, 2, "gpu", "01:00:00", "8G"};
  const SlurmScripts scripts = MakeSlurmScripts(job);
  EXPECT_NE(scripts.array.find("#SBATCH --array=0-3\n"), std::string::npos);
  EXPECT_NE(scripts.array.find("#SBATCH --cpus-per-task=2\n#SBATCH --mem=8G\n#SBATCH --partition=gpu\n"
                               "#SBATCH --time=01:00:00\n"),
            std::string::npos);
  EXPECT_NE(scripts.array.find("exec '/opt/p4d' batch '/data/in put' -o '/out' '--annotate-options' '/o.ini' "
                               "--shard \"$SLURM_ARRAY_TASK_ID/4\" --jobs 2\n"),
            std::string::npos);
  EXPECT_NE(scripts.merge.find("--merge\n"), std::string::npos);
  EXPECT_EQ(scripts.merge.find("--array"), std::string::npos);
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
}

}  // namespace
}  // namespace p4d::cli
