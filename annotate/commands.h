// The p4d subcommands. Each Add*Command registers one CLI11 subcommand whose flags map 1:1 to the fields of the
// stage's options struct; its callback runs the stage and throws InputError for bad input (exit 2 in main.cc).
#pragma once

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
void AddTrainCommand(CLI::App* app);  // train and windows
void AddAnnotateCommand(CLI::App* app);  // annotate and viz
void AddBenchCommand(CLI::App* app);
void AddGtCommand(CLI::App* app);  // gt static
void AddSensorCommand(CLI::App* app);
void AddBatchCommand(CLI::App* app);  // annotate over a dataset
void AddViewCommand(CLI::App* app);  // the offline 4D viewer page
void AddImportCommand(CLI::App* app);  // import rosbag
void AddRolloutCommand(CLI::App* app);  // closed-loop policy evaluation

}  // namespace p4d::cli
