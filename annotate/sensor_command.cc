// p4d sensor EPISODE: what the depth sensor of a recording does (geometry/sensor_fit.h).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "geometry/episode.h"
#include "geometry/sensor_fit.h"

namespace p4d::cli {
namespace {

struct SensorArgs {
  std::string episode;
  std::string summary;
  SensorFitOptions options;
};

void RunSensorCommand(const SensorArgs& args) {
  args.options.Check();
  const Episode episode = OpenEpisode(args.episode);
  ProgressBar progress;
  const SensorModel m = RunSensorFit(episode, args.options, &progress);
  nlohmann::json cameras = nlohmann::json::array();
  for (size_t c = 0; c < m.cameras.size(); ++c) {
    nlohmann::json table = nlohmann::json::array();
    for (const QuantisationBin& q : m.quantisation[c]) table.push_back({{"depth_m", q.depth_m}, {"step_m", q.step_m}});
    cameras.push_back({{"name", m.cameras[c]},
                       {"depth_noise_at_1m_m", m.noise[c].at_1m_m},
                       {"depth_noise_floor_m", m.noise[c].floor_m},
                       {"quantisation_at_1m_m", m.quantisation_at_1m_m[c]},
                       {"quantisation", table},
                       {"holes", m.holes[c]},
                       {"edge_holes", m.edge_holes[c]},
                       {"dark_holes", m.dark_holes[c]},
                       {"other_holes", m.other_holes[c]},
                       {"edge_pixels", m.edge_pixels[c]},
                       {"dark_pixels", m.dark_pixels[c]}});
    fmt::print("{}: depth noise {:.2f} mm x z^2 + {:.2f} mm floor; quantisation {:.2f} mm x z^2; holes {:.1f} % "
               "(edges {:.1f} %, dark {:.1f} %, elsewhere {:.1f} % of the pixels)\n",
               m.cameras[c], 1000 * m.noise[c].at_1m_m, 1000 * m.noise[c].floor_m, 1000 * m.quantisation_at_1m_m[c],
               100 * m.holes[c], 100 * m.edge_holes[c], 100 * m.dark_holes[c], 100 * m.other_holes[c]);
  }
  WriteSummary({{"command", "sensor"}, {"episode", args.episode}, {"options", OptionsJson(args.options)},
                {"cameras", cameras}},
               args.summary.empty() ? (std::filesystem::path(args.episode) / "sensor.json").string() : args.summary);
}

}  // namespace

void AddSensorCommand(CLI::App* app) {
  auto args = std::make_shared<SensorArgs>();
  CLI::App* sub = app->add_subcommand(
      "sensor", "Measure a recording's depth sensor: noise of still surfaces (floor + z^2), disparity quantisation, "
                "holes at edges, on dark surfaces and elsewhere (geometry/sensor_fit.h)");
  sub->add_option("EPISODE", args->episode, "Episode folder (P4D or TUM layout)")->required();
  AddOptionFlags(sub, &args->options);
  sub->add_option("--summary", args->summary, "The measurements as JSON (default: EPISODE/sensor.json)");
  sub->callback([args] { RunSensorCommand(*args); });
}

}  // namespace p4d::cli
