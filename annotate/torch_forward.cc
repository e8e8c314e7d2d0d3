// p4d's side of the commands that need libtorch (annotate/commands.h): each is listed with its description and, when
// given, p4d runs p4d-train in its place with the same arguments (exec: the same process, its exit code and output
// as they are). p4d-train parses the whole command line again, options file included.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"

namespace p4d::cli {
namespace {

[[noreturn]] void RunTorchProgram() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  const std::string program = (self.parent_path() / kTorchProgram).string();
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

void AddTorchCommands(CLI::App* app) {
  for (const TorchCommand& command : kTorchCommands) {
    CLI::App* sub = app->add_subcommand(command.name, command.description);
    // Every argument after the command's name, --help included, is p4d-train's to read; so are the command's keys in
    // an options file.
    sub->set_help_flag();
    sub->prefix_command();
    sub->allow_config_extras(CLI::config_extras_mode::ignore);
    sub->callback([] { RunTorchProgram(); });
  }
}

void RunBenchTrain(int, int, const std::string&) { RunTorchProgram(); }

}  // namespace p4d::cli
