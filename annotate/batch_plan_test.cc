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

TEST(BatchPlanTest, RosBagsAndRos2RecordingsInAFolderAreEpisodes) {
  const fs::path dir = testing::TempDir();
  testing::WriteText(dir / "take_1.bag", "#ROSBAG V2.0\n");
  testing::WriteText(dir / "take_2.mcap", "\x89MCAP0\r\n");
  testing::WriteText(dir / "take_3.db3", "");
  testing::WriteText(dir / "take_4" / "metadata.yaml", "rosbag2_bagfile_information: {}\n");
  testing::WriteText(dir / "notes" / "readme.txt", "not a recording\n");
  const std::vector<BatchEntry> entries = ReadBatchEntries(dir.string());
  EXPECT_EQ(Keys(entries), (std::vector<std::string>{"take_1", "take_2", "take_3", "take_4"}));
  EXPECT_EQ(entries[3].episode, (dir / "take_4").string());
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
  EXPECT_NE(error_of("d.csv", "nothing_here\n").find("line 1: path: expected an episode folder, a ROS bag or a robomimic"),
            std::string::npos);
  EXPECT_NE(error_of("e.yaml", "entries:\n  - key: x\n").find("entries[0].path"), std::string::npos);
  EXPECT_NE(error_of("f.yaml", "entries:\n  - path: ep\n    demos: [1]\n").find("demos only for HDF5"),
            std::string::npos);
  EXPECT_NE(error_of("g.csv", "lift.hdf5,,x\n").find("demos: expected demo numbers, found 'x'"), std::string::npos);
}

// A LIBERO-like demo: images only, the model's XML and states.
void MakeLiberoDemo(const fs::path& path, int eye_width) {
  H5::H5File file(path.string(), H5F_ACC_TRUNC);
  H5::Group demo = file.createGroup("data").createGroup("demo_0");
  H5::Group obs = demo.createGroup("obs");
  const hsize_t agent[4] = {2, 4, 6, 3}, eye[4] = {2, 4, static_cast<hsize_t>(eye_width), 3}, states[2] = {2, 3};
  obs.createDataSet("agentview_rgb", H5::PredType::NATIVE_UINT8, H5::DataSpace(4, agent));
  obs.createDataSet("eye_in_hand_rgb", H5::PredType::NATIVE_UINT8, H5::DataSpace(4, eye));
  demo.createDataSet("states", H5::PredType::NATIVE_DOUBLE, H5::DataSpace(2, states));
  const std::string xml = R"(<mujoco><worldbody><camera name="agentview"/><body><camera mode="fixed" )"
                          R"(name="robot0_eye_in_hand"/></body></worldbody></mujoco>)";
  const H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  demo.createAttribute("model_file", type, H5::DataSpace(H5S_SCALAR)).write(type, xml);
}

TEST(BatchPlanTest, DemosWithoutDepthAreRenderedAtTheirCamerasAndResolution) {
  const fs::path dir = testing::TempDir();
  MakeLiberoDemo(dir / "libero.hdf5", 6);
  const std::vector<BatchEntry> entries = ReadBatchEntries((dir / "libero.hdf5").string());
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].render_cameras, (std::vector<std::string>{"agentview", "robot0_eye_in_hand"}));
  EXPECT_EQ(entries[0].render_width, 6);
  EXPECT_EQ(entries[0].render_height, 4);
  MakeDemoFile(dir / "robomimic.hdf5", {0});  // no model_file: read straight from the file
  EXPECT_TRUE(ReadBatchEntries((dir / "robomimic.hdf5").string())[0].render_cameras.empty());
  MakeLiberoDemo(dir / "mixed.hdf5", 8);
  try {
    ReadBatchEntries((dir / "mixed.hdf5").string());
    FAIL() << "expected an error for images of two sizes";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("eye_in_hand_rgb: expected 6x4 images like the demo's other cameras, found 8x4"),
              std::string::npos) << e.what();
  }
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
  EXPECT_INPUT_ERROR(ParseShard("4/4", "--shard"), "--shard: expected i/n with 0 <= i < n, found '4/4'");
  EXPECT_INPUT_ERROR(ParseShard("1", "--shard"), "--shard: expected i/n with 0 <= i < n, found '1'");
}

TEST(BatchPlanTest, SlurmScriptsRunTheShardsThenMerge) {
  const SlurmJob job{"/opt/p4d", "/data/in put", "/out", {"--annotate-options", "/o.ini"}, 4, 2, "gpu", "01:00:00",
                     "8G"};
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
