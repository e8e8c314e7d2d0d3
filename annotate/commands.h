// The p4d subcommands. Each Add*Command registers one CLI11 subcommand whose flags map 1:1 to the fields of the
// stage's options struct; its callback runs the stage and throws InputError for bad input (exit 2 in main.cc).
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace p4d::cli {

void AddInfoCommand(CLI::App* app);
void AddLiftCommand(CLI::App* app);
void AddExportCommand(CLI::App* app);
void AddIntrinsicsCommand(CLI::App* app);
void AddSynthCommand(CLI::App* app);
void AddSimulateCommand(CLI::App* app);
void AddTargetCommand(CLI::App* app);
void AddCalibrateCommand(CLI::App* app);
void AddEvalCommand(CLI::App* app);
void AddTrackCommand(CLI::App* app);
void AddSegmentCommand(CLI::App* app);
void AddAnnotateCommand(CLI::App* app);  // annotate and viz
void AddBenchCommand(CLI::App* app);
void AddGtCommand(CLI::App* app);  // gt static
void AddSensorCommand(CLI::App* app);
void AddBatchCommand(CLI::App* app);  // annotate over a dataset
void AddViewCommand(CLI::App* app);  // the offline 4D viewer page
void AddImportCommand(CLI::App* app);  // import rosbag

// The commands that need libtorch live in a program of their own, p4d-train (built beside p4d): train, windows,
// rollout and `bench train`. p4d lists them and runs p4d-train in its place for them (annotate/torch_forward.cc), so
// that every other command starts without loading libtorch (half a second and ~100 MB of every process).
// AddTorchCommands registers them: in p4d-train the commands themselves (torch_commands.cc), in p4d their
// hand-over.
struct TorchCommand {
  const char* name;
  const char* description;
};
inline constexpr TorchCommand kTorchCommands[] = {
    {"train", "Train the minimal Pri4R policy (point-track head + action head) on episodes and their tracks; "
              "export the inference policy without the head."},
    {"windows", "Write the training windows (tracks, targets, masks, actions, proprio) of episodes as HDF5."},
    {"rollout", "Run an exported policy (policy.pt) closed-loop in MuJoCo from randomised initial states of a task: "
                "success rate with a 95 % interval, per-episode results, a video."},
};
inline constexpr const char* kTorchProgram = "p4d-train";  // its file name, beside p4d
void AddTorchCommands(CLI::App* app);
// p4d bench train (the training step benchmark): run here in p4d-train, handed over in p4d.
void RunBenchTrain(int repetitions, int threads, const std::string& json);

// In p4d-train only (AddTorchCommands): train and windows; rollout.
void AddTrainCommand(CLI::App* app);
void AddRolloutCommand(CLI::App* app);

}  // namespace p4d::cli
