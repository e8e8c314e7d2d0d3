// The commands that need libtorch — train, windows, rollout — as p4d and p4d-train share them (annotate/
// commands.h): their arguments and flags (train_command.cc, rollout_command.cc: both programs, so that both parse,
// check and explain the same command lines and options files) and their Run functions, which p4d-train defines
// (torch_commands.cc) and p4d defines as running p4d-train in its place (torch_forward.cc).
#pragma once

#include <string>
#include <vector>

#include "train/rollout/rollout.h"
#include "train/train.h"
#include "train/windows.h"

namespace p4d::cli {

struct SourceArgs {
  std::vector<std::string> episodes;
  std::vector<std::string> tracks;      // explicit tracks files, one per episode
  std::string tracks_file = "tracks.h5";  // otherwise this file inside each episode
};

struct TrainArgs {
  SourceArgs sources;
  std::string output;
  TrainOptions options;
};

struct WindowsArgs {
  SourceArgs sources;
  std::string output;
  WindowOptions options;
  std::vector<int> windows;
};

struct RolloutArgs {
  std::string policy;
  std::string model;
  std::string task;
  std::string output;
  SimModelOptions model_options;
  RolloutOptions options;
};

void RunTrainCommand(const TrainArgs& args);
void RunWindowsCommand(const WindowsArgs& args);
void RunRolloutCommand(const RolloutArgs& args);

}  // namespace p4d::cli
