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
void AddTrainCommand(CLI::App* app);  // train and windows
void AddRolloutCommand(CLI::App* app);  // closed-loop policy evaluation

// The commands that need libtorch — train, windows, rollout and `bench train` — run in a program of their own,
// p4d-train (built beside p4d). Both programs register every command with its flags (the same command lines and
// options files are accepted and refused), but p4d runs p4d-train in place of the torch ones (exec, the same
// arguments: annotate/torch_forward.cc), so that every other command starts without loading libtorch (half a
// second and ~80 MB of every process). Their Run functions: annotate/torch_commands.h.
inline constexpr const char* kTorchProgram = "p4d-train";  // its file name, beside p4d
// p4d bench train (the training step benchmark).
void RunBenchTrain(int repetitions, int threads, const std::string& json);

}  // namespace p4d::cli
