// p4d: the P4D command line. Exit codes: 0 success, 2 bad input (one line naming file, field, expected and found),
// 1 internal error.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"
#include "geometry/robomimic_episode.h"

int main(int argc, char** argv) {
  p4d::cli::SetCommandLine(argc, argv);
  p4d::RegisterRobomimicEpisodes();  // FILE.hdf5#demo_N episodes for every command
  CLI::App app{"P4D: 3D point tracks from calibrated RGB-D robot demonstrations.\n"
               "Units are in option names (_m metres, _px pixels, _s seconds); world frame z up."};
  app.set_version_flag("--version", P4D_VERSION);
  app.require_subcommand(1);
  // One options file for any command (CLI11 config: TOML or INI, a [command] section whose keys are the long flag
  // names). CLI11 reads config files at the top level only, so `--options FILE` is accepted anywhere on the line
  // and moved to the front.
  app.set_config("--options", "", "Options file (TOML/INI): [annotate] then num-points = 512, one flag per line");
  p4d::cli::AddInfoCommand(&app);
  p4d::cli::AddLiftCommand(&app);
  p4d::cli::AddExportCommand(&app);
  p4d::cli::AddViewCommand(&app);
  p4d::cli::AddIntrinsicsCommand(&app);
  p4d::cli::AddSynthCommand(&app);
  p4d::cli::AddSimulateCommand(&app);
  p4d::cli::AddTargetCommand(&app);
  p4d::cli::AddCalibrateCommand(&app);
  p4d::cli::AddEvalCommand(&app);
  p4d::cli::AddTrackCommand(&app);
  p4d::cli::AddSegmentCommand(&app);
  p4d::cli::AddTrainCommand(&app);
  p4d::cli::AddAnnotateCommand(&app);  // annotate and viz
  p4d::cli::AddBenchCommand(&app);
  p4d::cli::AddGtCommand(&app);
  p4d::cli::AddSensorCommand(&app);
  p4d::cli::AddBatchCommand(&app);
  std::vector<std::string> args = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--options" && i + 1 < argc) {
      args.insert(args.begin() + 1, {arg, argv[++i]});
    } else if (arg.rfind("--options=", 0) == 0) {
      args.insert(args.begin() + 1, arg);
    } else {
      args.push_back(arg);
    }
  }
  try {
    std::vector<const char*> reordered;
    for (const std::string& arg : args) reordered.push_back(arg.c_str());
    app.parse(static_cast<int>(reordered.size()), reordered.data());
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "p4d: error: %s (run with --help for the options)\n", e.what());
    return 2;
  } catch (const p4d::InputError& e) {
    std::fprintf(stderr, "p4d: error: %s\n", e.what());
    return 2;
  } catch (const p4d::InternalError& e) {
    std::fprintf(stderr, "p4d: internal error (a bug, please report it): %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "p4d: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
