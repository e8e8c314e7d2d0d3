// p4d import rosbag BAG... -o EPISODE: a ROS 1 bag recording (realsense-ros, RealSense Viewer, --topics) or a ROS 2
// recording (rosbag2 folder, .mcap, .db3) as an episode (geometry/rosbag/rosbag_import.h), with a summary JSON of
// what was paired, dropped and registered. `p4d import rosbag2` is the same, refusing ROS 1 bags.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "geometry/rosbag/rosbag_import.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct ImportArgs {
  bool ros2_only = false;  // p4d import rosbag2
  std::vector<std::string> bags;
  std::vector<std::string> topics;  // NAME=COLOR,DEPTH[,COLOR_INFO[,DEPTH_INFO]]
  std::string output;
  std::string summary;
  RosbagImportOptions options;
};

nlohmann::json CameraJson(const BagCameraSummary& c) {
  return {{"name", c.name},
          {"color_topic", c.color_topic},
          {"depth_topic", c.depth_topic},
          {"color_encoding", c.color_encoding},
          {"depth_encoding", c.depth_encoding},
          {"registration", c.registration},
          {"extrinsics", c.extrinsics},
          {"color_messages", c.color_messages},
          {"depth_messages", c.depth_messages},
          {"color_unpaired", c.color_unpaired},
          {"depth_unpaired", c.depth_unpaired},
          {"depth_out_of_range_pixels", c.depth_out_of_range},
          {"max_sync_offset_ms", c.max_sync_offset_ms}};
}

void RunImportRosbag(const ImportArgs& args) {
  args.options.Check();
  if (args.ros2_only) {
    for (const std::string& path : args.bags) {
      if (!IsRos2Recording(path)) {
        throw InputError(path, "recording", "a ROS 2 recording (a rosbag2 folder with metadata.yaml, .mcap or .db3)",
                         "another path (ROS 1 bags: p4d import rosbag)");
      }
    }
  }
  RosbagImportInput input;
  input.bags = args.bags;
  input.output = args.output;
  for (const std::string& spec : args.topics) input.cameras.push_back(ParseTopicsSpec(spec));
  CheckOutputFolder("-o", args.output, args.bags);
  const std::string summary_path =
      args.summary.empty() ? (fs::path(args.output) / "import.summary.json").string() : args.summary;
  if (!args.summary.empty()) CheckOutputFile("--summary", summary_path, args.bags);
  // A failed import removes the folder it created (the importer's output folders are recorded by the OutputRun); a
  // killed one is resumed by the next run (.p4d_import).
  ProgressBar progress;
  const RosbagImportSummary s = RunRosbagImport(input, args.options, &progress);
  nlohmann::json cameras = nlohmann::json::array();
  for (const BagCameraSummary& c : s.cameras) cameras.push_back(CameraJson(c));
  WriteSummary({{"command", args.ros2_only ? "import rosbag2" : "import rosbag"},
                {"bags", args.bags},
                {"storage", s.storage},
                {"files", s.files},
                {"missing_splits", s.missing_splits},
                {"cut_short_bytes", s.cut_short_bytes},
                {"episode", args.output},
                {"layout", s.layout},
                {"options", OptionsJson(args.options)},
                {"frames", s.frames},
                {"frames_kept", s.frames_kept},
                {"reference_frames_dropped", s.reference_frames_dropped},
                {"joint_state_messages", s.joint_state_messages},
                {"joint_names", s.joint_names},
                {"frames_without_joint_state", s.frames_without_joint_state},
                {"cameras", cameras}},
               summary_path);
  for (const BagCameraSummary& c : s.cameras) {
    Log("import", fmt::format("{}: {} colour / {} depth images, depth {}, pose {}", c.name, c.color_messages,
                              c.depth_messages, c.registration, c.extrinsics));
  }
  if (!s.missing_splits.empty()) {
    Log("import", fmt::format("{} missing splits skipped (--skip-missing-splits), the first {}",
                              s.missing_splits.size(), s.missing_splits.front()));
  }
  if (s.cut_short_bytes > 0) {
    Log("import", fmt::format("the recording was cut short: its last {} bytes hold a record cut short (not read)",
                              s.cut_short_bytes));
  }
  fmt::print("wrote {} ({}, {} layout, {}, {} frames; {} colour images of the first camera without a match dropped)\n",
             args.output, s.storage, s.layout, Count(s.cameras.size(), "camera"), s.frames, s.reference_frames_dropped);
}

// `import rosbag` and `import rosbag2`: the same command (rosbag2 refuses ROS 1 bags).
void AddRosbagCommand(CLI::App* import, bool ros2_only) {
  auto args = std::make_shared<ImportArgs>();
  args->ros2_only = ros2_only;
  CLI::App* sub = import->add_subcommand(
      ros2_only ? "rosbag2" : "rosbag",
      ros2_only ? "A ROS 2 recording (ros2 bag record: a rosbag2 folder of MCAP or sqlite3 .db3 files, or one such "
                  "file) as an episode, as p4d import rosbag reads it."
                : "A ROS 1 bag (rosbag record of realsense-ros, a RealSense Viewer .bag, other RGB-D drivers with "
                  "--topics) or a ROS 2 recording (a rosbag2 folder, .mcap or .db3) as an episode: camera_info "
                  "intrinsics, depth registered to colour, frames paired by header stamp, poses from /tf_static, "
                  "joint states as proprio.csv.");
  sub->add_option("BAG", args->bags,
                  "Bag files (one recording; topics may be split across them), or one ROS 2 recording")
      ->required();
  sub->add_option("-o,--output", args->output, "Episode folder to write (new or empty; an interrupted import resumes)")
      ->required();
  sub->add_option("--topics", args->topics,
                  "A camera as NAME=COLOR_TOPIC,DEPTH_TOPIC[,COLOR_INFO_TOPIC[,DEPTH_INFO_TOPIC]] (repeatable; "
                  "default: the realsense-ros or RealSense Viewer layout found in the bag)");
  sub->add_option("--summary", args->summary, "Summary JSON (default: EPISODE/import.summary.json)");
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunImportRosbag(*args); });
}

}  // namespace

void AddImportCommand(CLI::App* app) {
  CLI::App* import = app->add_subcommand("import", "Turn recordings of other tools into episodes.");
  import->require_subcommand(1);
  AddRosbagCommand(import, false);
  AddRosbagCommand(import, true);
}

}  // namespace p4d::cli
