#include "tracks/sim/sim_demos.h"

#include <fmt/core.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/random.h"
#include "tracks/sim/sim_episode.h"
#include "tracks/sim/sim_tracks.h"
#include "tracks/tracks_io.h"

namespace p4d {
namespace fs = std::filesystem;

uint64_t EpisodeSeed(uint64_t seed, int index, uint64_t salt) {
  Random random{seed ^ (salt * 0x9E3779B97F4A7C15ull) ^ (static_cast<uint64_t>(index) * 0xBF58476D1CE4E5B9ull)};
  return random.Next();
}

namespace {

SimEpisodeOptions EpisodeOptions(const SimTask& task, const SimDemosOptions& options) {
  SimEpisodeOptions episode;
  episode.render.width = options.width;
  episode.render.height = options.height;
  episode.labels.robot_root_body = task.robot_root_body;
  episode.cameras = options.cameras;
  return episode;
}

SimTracksOptions TracksOptions(const SimTask& task, const SimDemosOptions& options, uint64_t seed) {
  SimTracksOptions tracks;
  tracks.render.width = options.width;
  tracks.render.height = options.height;
  tracks.labels.robot_root_body = task.robot_root_body;
  tracks.cameras = options.cameras;
  tracks.sampling.num_points = options.num_points;
  tracks.sampling.seed = seed;
  tracks.sampling.cube_center_m = options.cube_center_m;
  tracks.sampling.cube_side_m = options.cube_side_m;
  return tracks;
}

// One demonstration into `folder` (states, episode, tracks; the tracks file last).
SimDemoResult WriteDemo(SimModel* model, const SimTask& task, const SimDemosOptions& options, int index,
                        const fs::path& folder) {
  SimDemoResult result;
  result.name = folder.filename().string();
  result.seed = EpisodeSeed(options.seed, index, kDemoSeedSalt);
  const std::vector<double> initial = RandomInitialState(task, *model, result.seed);
  bool holding = false;
  const SimStateSequence states = RunTaskDemo(task, model, initial, &result.ik_error_m, &holding);
  result.frames = states.size();
  const int last = states.size() - 1;
  const std::vector<double> final_qpos(states.qpos.begin() + static_cast<size_t>(last) * states.nq,
                                       states.qpos.begin() + static_cast<size_t>(last + 1) * states.nq);
  model->SetPositions(final_qpos.data(), states.time_s[last]);
  // As in rollouts: the goal reached with the body released.
  result.success = TaskSucceeded(task, *model, final_qpos, &result.success_measure) && !holding;
  const fs::path tracks_path = folder / "gt_tracks.h5";
  if (fs::exists(tracks_path)) {
    result.kept = true;
    return result;
  }
  RunSimulateRender(model, states, folder.string(), EpisodeOptions(task, options), nullptr);  // resumes a folder
  WriteSimStatesCsv(states, (folder / "states.csv").string());
  SimTracksResult tracks = RunSimulateTracks(model, states, TracksOptions(task, options, result.seed), nullptr);
  tracks.tracks.metadata = {P4D_VERSION,
                            "p4d simulate demos",
                            "",
                            RigToYaml(tracks.rig),
                            folder.string(),
                            /*hidden_positions_exact=*/true};
  WriteTracks(tracks.tracks, tracks_path.string());
  return result;
}

void WriteIndexAndList(const SimTask& task, const SimDemosOptions& options, const SimDemosSummary& summary,
                       const fs::path& out) {
  nlohmann::json entries = nlohmann::json::array(), demos = nlohmann::json::array();
  for (const SimDemoResult& d : summary.demos) {
    demos.push_back({{"name", d.name},
                     {"seed", d.seed},
                     {"success", d.success},
                     {"success_measure", d.success_measure},
                     {"ik_error_m", d.ik_error_m},
                     {"frames", d.frames}});
    if (!d.success) continue;
    entries.push_back({{"key", d.name},
                       {"episode", fs::absolute(out / d.name).lexically_normal().string()},
                       {"status", "done"},
                       {"tracks", d.name + "/gt_tracks.h5"}});
  }
  WriteFileAtomically((out / "index.json").string(),
                      nlohmann::json({{"command", "p4d simulate demos"}, {"entries", entries}}).dump(2) + "\n");
  WriteFileAtomically((out / "demos.json").string(), nlohmann::json({{"task", task.path},
                                                                     {"count", options.count},
                                                                     {"seed", options.seed},
                                                                     {"succeeded", summary.succeeded},
                                                                     {"demos", demos}})
                                                             .dump(2) +
                                                         "\n");
}

}  // namespace

SimDemosSummary RunSimulateDemos(SimModel* model, const SimTask& task, const std::string& out_folder,
                                 const SimDemosOptions& options, Progress* progress) {
  options.Check();
  CheckTask(task, *model);
  const fs::path out(out_folder);
  fs::create_directories(out);
  SimDemosSummary summary;
  ProgressStart(progress, "demos", options.count);
  for (int i = 0; i < options.count; ++i) {
    summary.demos.push_back(WriteDemo(model, task, options, i, out / fmt::format("demo_{:04d}", i)));
    summary.succeeded += summary.demos.back().success;
    summary.kept += summary.demos.back().kept;
    ProgressAdvance(progress);
  }
  ProgressFinish(progress);
  WriteIndexAndList(task, options, summary, out);
  return summary;
}

}  // namespace p4d
