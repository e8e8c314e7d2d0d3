// p4d: the P4D command line. Exit codes: 0 success, 2 bad input (one line naming file, field, expected and found),
// 1 internal error.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"

int main(int argc, char** argv) {
  p4d::cli::SetCommandLine(argc, argv);
  CLI::App app{"P4D: 3D point tracks from calibrated RGB-D robot demonstrations.\n"
               "Units are in option names (_m metres, _px pixels, _s seconds); world frame z up."};
  app.set_version_flag("--version", P4D_VERSION);
  app.require_subcommand(1);
  p4d::cli::AddInfoCommand(&app);
  p4d::cli::AddLiftCommand(&app);
  p4d::cli::AddExportCommand(&app);
  p4d::cli::AddIntrinsicsCommand(&app);
  p4d::cli::AddSynthCommand(&app);
  p4d::cli::AddSimulateCommand(&app);
  p4d::cli::AddTargetCommand(&app);
  p4d::cli::AddCalibrateCommand(&app);
  p4d::cli::AddEvalCommand(&app);
  p4d::cli::AddTrackCommand(&app);
  p4d::cli::AddSegmentCommand(&app);
  p4d::cli::AddTrainCommand(&app);
  p4d::cli::AddBenchCommand(&app);
  try {
    app.parse(argc, argv);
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
