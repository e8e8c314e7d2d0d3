// p4d: the P4D command line (also p4d-train's, which holds the commands that link libtorch: annotate/commands.h). Exit codes: 0 success, 2 bad input (one line naming file, field, expected and found),
// 1 internal error.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text_lines.h"
#include "geometry/robomimic/robomimic_episode.h"
#include "geometry/rosbag/rosbag_import.h"

namespace {

// "FILE: SECTION.KEY: expected an option of p4d SECTION (closest: NAME), found an unknown key" for an options-file
// key CLI11 could not place; empty when `message` is not that error.
std::string UnknownOptionKey(CLI::App& app, const std::string& options_file, const std::string& message) {
  static const std::string kPrefix = "INI was not able to parse ";
  if (message.rfind(kPrefix, 0) != 0) return "";
  std::string item = message.substr(kPrefix.size());
  for (char& c : item) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';  // one printable line
  }
  const size_t dot = item.rfind('.');
  const std::string key = dot == std::string::npos ? item : item.substr(dot + 1);
  CLI::App* sub = &app;
  std::string section;
  std::istringstream parts(dot == std::string::npos ? "" : item.substr(0, dot));
  for (std::string part; std::getline(parts, part, '.');) {
    try {
      sub = sub->get_subcommand(part);
      section += (section.empty() ? "" : " ") + part;
    } catch (const CLI::OptionNotFound&) {
      break;
    }
  }
  std::string closest;
  size_t best = std::string::npos;
  for (const CLI::Option* option : sub->get_options()) {
    for (const std::string& name : option->get_lnames()) {
      const size_t d = p4d::EditDistance(name, key);
      if (d < best) best = d, closest = name;
    }
  }
  if (section.empty()) {
    return options_file + ": " + item + ": expected 'name = value' lines under a [command] section, found another line";
  }
  return options_file + ": " + item + ": expected an option of p4d " + section +
         (closest.empty() ? "" : " (closest: " + closest + ")") + ", found an unknown key";
}

// "FILE: SECTION.KEY: expected a value of --KEY's type (see p4d SECTION --help), found 'VALUE'" when CLI11 could not
// convert a value that the options file gave (CLI11 names only the flag); empty otherwise.
std::string BadOptionValue(const std::string& options_file, const std::string& message) {
  static const std::regex pattern("^Could not convert: --([A-Za-z0-9-]+) = (.*)$");
  std::smatch match;
  if (options_file.empty() || !std::regex_match(message, match, pattern)) return "";
  std::ifstream in(options_file);
  std::string section;
  for (std::string line; std::getline(in, line);) {
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos) continue;
    if (line[start] == '[') {
      section = line.substr(start + 1, line.find(']') - start - 1);
      continue;
    }
    const size_t equals = line.find('=');
    if (equals == std::string::npos) continue;
    std::string key = line.substr(start, equals - start);
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key == match[1].str()) {
      return options_file + ": " + section + "." + key + ": expected a value of --" + key + "'s type (see p4d " +
             section + " --help), found '" + match[2].str() + "'";
    }
  }
  return "";
}

// `message` with control bytes written as \xNN: one printable line whatever bytes a file held.
std::string Printable(const std::string& message) {
  std::string out;
  for (const char ch : message) {
    const unsigned char byte = static_cast<unsigned char>(ch);
    if (byte < 0x20 || byte == 0x7F) {
      char escaped[8];
      std::snprintf(escaped, sizeof(escaped), "\\x%02x", byte);
      out += escaped;
    } else {
      out += ch;
    }
  }
  return out;
}

// The command line `argv`: parsed and run, the exit code returned (errors printed as one line). main() runs it
// once; a worker of p4d batch forked from this process runs its entry's command line with it (cli_common.h).
int RunCommandLine(int argc, char** argv) {
  p4d::cli::SetCommandLine(argc, argv);
  CLI::App app{"P4D: 3D point tracks from calibrated RGB-D robot demonstrations.\n"
               "Units are in option names (_m metres, _px pixels, _s seconds); world frame z up."};
  app.set_version_flag("--version", P4D_VERSION);
  app.require_subcommand(1);
  // One options file for any command (CLI11 config: TOML or INI, a [command] section whose keys are the long flag
  // names). CLI11 reads config files at the top level only, so `--options FILE` is accepted anywhere on the line
  // and moved to the front.
  app.set_config("--options", "", "Options file (TOML/INI): [annotate] then num-points = 512, one flag per line");
  // An options file key no flag of its section knows is an error (a misspelt option would otherwise never apply).
  app.allow_config_extras(CLI::config_extras_mode::error);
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
  p4d::cli::AddTrainCommand(&app);  // train and windows (run by p4d-train: annotate/commands.h)
  p4d::cli::AddAnnotateCommand(&app);  // annotate and viz
  p4d::cli::AddBenchCommand(&app);
  p4d::cli::AddGtCommand(&app);
  p4d::cli::AddSensorCommand(&app);
  p4d::cli::AddBatchCommand(&app);
  p4d::cli::AddImportCommand(&app);
  p4d::cli::AddRolloutCommand(&app);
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
    // A command that fails removes what it wrote and puts back what it replaced (core/atomic_file.h): the run is
    // undone as this goes out of scope with the exception, before the message is printed.
    p4d::OutputRun outputs;
    app.parse(static_cast<int>(reordered.size()), reordered.data());
    outputs.Keep();
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string options_file;
    for (size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i] == "--options") options_file = args[i + 1];
      if (args[i].rfind("--options=", 0) == 0) options_file = args[i].substr(10);
    }
    std::string unknown = UnknownOptionKey(app, options_file, e.what());
    if (unknown.empty()) unknown = BadOptionValue(options_file, e.what());
    if (!unknown.empty()) {
      std::fprintf(stderr, "p4d: error: %s\n", Printable(unknown).c_str());
      return 2;
    }
    std::fprintf(stderr, "p4d: error: %s (run with --help for the options)\n", Printable(e.what()).c_str());
    return 2;
  } catch (const p4d::InputError& e) {
    std::fprintf(stderr, "p4d: error: %s\n", Printable(e.what()).c_str());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // The file system refused a path the user gave (a symlink loop, a name too long, no permission): bad input.
    std::fprintf(stderr, "p4d: error: %s: file system: expected an accessible path, found %s\n",
                 Printable(e.path1().string()).c_str(), Printable(e.code().message()).c_str());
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

}  // namespace

int main(int argc, char** argv) {
  // Episode formats beyond geometry's folders, for every command, asked in this order: FILE.hdf5#demo_N, then ROS
  // bags and recordings read straight from the bag.
  p4d::RegisterEpisodeFormat(p4d::RobomimicEpisodeFormat());
  p4d::RegisterEpisodeFormat(p4d::RosbagEpisodeFormat());
  p4d::cli::SetCommandLineRunner(&RunCommandLine);
  return RunCommandLine(argc, argv);
}
