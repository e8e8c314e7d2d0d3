// p4d's side of the commands that need libtorch (annotate/commands.h): once p4d has parsed and checked the command
// line as p4d-train would (the flags are registered in both), it runs p4d-train in its place with the same
// arguments (exec: the same process, its exit code and output as they are).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/torch_commands.h"
#include "core/error.h"

namespace p4d::cli {
namespace {

[[noreturn]] void RunTorchProgram() {
  const std::string program = (std::filesystem::path(ProgramPath()).parent_path() / kTorchProgram).string();
  std::vector<char*> argv;
  for (const std::string& argument : CommandArguments()) argv.push_back(const_cast<char*>(argument.c_str()));
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  ::execv(program.c_str(), argv.data());
  throw InternalError(program + ": cannot run the training program beside p4d (" + std::strerror(errno) +
                      "); it runs train, windows, rollout and bench train: build the p4d-train target");
}

}  // namespace

void RunTrainCommand(const TrainArgs&) { RunTorchProgram(); }
void RunWindowsCommand(const WindowsArgs&) { RunTorchProgram(); }
void RunRolloutCommand(const RolloutArgs&) { RunTorchProgram(); }
void RunBenchTrain(int, int, const std::string&) { RunTorchProgram(); }

}  // namespace p4d::cli
