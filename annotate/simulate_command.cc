// p4d simulate {script, render, tracks}: MuJoCo scenes -> state sequences, rendered episodes, ground-truth tracks.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "tracks/sim/sim_demos.h"
#include "tracks/sim/sim_episode.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_script.h"
#include "tracks/sim/sim_tracks.h"
#include "tracks/tracks_io.h"

namespace p4d::cli {
namespace fs = std::filesystem;
namespace {

struct ModelArgs {
  std::string model;
  SimModelOptions options;
};

void AddModelOptions(CLI::App* sub, ModelArgs* args) {
  sub->add_option("MODEL", args->model, "MJCF file (.xml) or robomimic HDF5 file (.hdf5, .h5)")->required();
  AddOptionFlags(sub, &args->options);
}

std::unique_ptr<SimModel> LoadModelAndStates(const ModelArgs& model_args, const std::string& states_path,
                                             SimStateSequence* states) {
  std::unique_ptr<SimModel> model = SimModel::Load(model_args.model, model_args.options);
  *states = ReadSimStates(states_path, *model, model_args.options.demo);
  return model;
}

// ---- script ----

struct ScriptArgs {
  ModelArgs model;
  std::string script;
  std::string output;
};

void RunScript(const ScriptArgs& args) {
  CheckOutputFile("-o", args.output, {args.model.model, args.script});
  std::unique_ptr<SimModel> model = SimModel::Load(args.model.model, args.model.options);
  const SimMotionScript script = ReadMotionScript(args.script);
  const SimStateSequence states = RunMotionScript(model.get(), script);
  WriteSimStatesCsv(states, args.output);
  Log("simulate script", fmt::format("{} states ({:.2f} s at {} fps, nq {}, nv {}) -> {}", states.size(),
                                     states.time_s.back(), script.fps, states.nq, states.nv, args.output));
}

// ---- render ----

struct RenderArgs {
  ModelArgs model;
  std::string states;
  std::string output;
  std::string summary;
  SimEpisodeOptions options;
};

void RunRender(const RenderArgs& args) {
  args.options.Check();
  CheckOutputFolder("-o", args.output, {args.model.model, args.states});
  if (!args.summary.empty()) CheckOutputFile("--summary", args.summary, {args.model.model, args.states});
  SimStateSequence states;
  std::unique_ptr<SimModel> model = LoadModelAndStates(args.model, args.states, &states);
  ProgressBar progress;
  const SimEpisodeSummary summary = RunSimulateRender(model.get(), states, args.output, args.options, &progress);
  nlohmann::json json = {{"command", "simulate render"},
                         {"model", args.model.model},
                         {"states", args.states},
                         {"episode", args.output},
                         {"frames", summary.num_frames},
                         {"frames_rendered", summary.frames_rendered},
                         {"cameras", summary.cameras},
                         {"camera_moving", summary.camera_moving},
                         {"depth_valid_fraction", summary.depth_valid_fraction},
                         {"ms_per_render", summary.ms_per_render},
                         {"sensor_model", args.options.sensor.enabled()},
                         {"png_compression", args.options.png.png_compression}};
  WriteSummary(json, args.summary.empty() ? (fs::path(args.output) / "render_summary.json").string() : args.summary);
  fmt::print("wrote episode {} ({} x {}, {}x{}; {} rendered now, {:.1f} ms per view)\n",
             args.output, Count(summary.cameras.size(), "camera"), Count(summary.num_frames, "frame"), args.options.render.width,
             args.options.render.height, Count(summary.frames_rendered, "frame"), summary.ms_per_render);
}

// ---- tracks ----

struct TracksArgs {
  ModelArgs model;
  std::string states;
  std::string output;
  std::string summary;
  SimTracksOptions options;
};

void RunTracks(const TracksArgs& args) {
  args.options.Check();
  CheckOutputFile("-o", args.output, {args.model.model, args.states});
  CheckOutputFile("--summary", SummaryPath(args.summary, args.output),
                  {args.model.model, args.states});
  SimStateSequence states;
  std::unique_ptr<SimModel> model = LoadModelAndStates(args.model, args.states, &states);
  ProgressBar progress;
  SimTracksResult result = RunSimulateTracks(model.get(), states, args.options, &progress);
  const nlohmann::json options = OptionsJson(args.options);
  result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(result.rig), args.model.model,
                            /*hidden_positions_exact=*/true};
  WriteTracks(result.tracks, args.output);
  const SimTracksSummary& s = result.summary;
  nlohmann::json json = {
      {"command", "simulate tracks"},
      {"model", args.model.model},
      {"states", args.states},
      {"tracks", args.output},
      {"states_read", s.num_states},
      {"frames", s.num_frames},
      {"points", s.num_points},
      {"points_per_label",
       {{"robot", s.points_per_label[2]}, {"object", s.points_per_label[3]}, {"background", s.points_per_label[1]}}},
      {"surface_area_in_cube_m2",
       {{"robot", s.surface_area_m2[2]}, {"object", s.surface_area_m2[3]}, {"background", s.surface_area_m2[1]}}},
      {"cameras", s.cameras},
      {"visible_fraction_per_camera", s.visible_fraction_per_camera},
      {"visible_fraction", s.visible_fraction},
      {"max_displacement_m", s.max_displacement_m},
      {"options", options}};
  WriteSummary(json, SummaryPath(args.summary, args.output));
  fmt::print("wrote {}: {} tracks x {} frames (robot {}, object {}, background {}); visible {:.1f} %\n", args.output,
             s.num_points, s.num_frames, s.points_per_label[2], s.points_per_label[3], s.points_per_label[1],
             100 * s.visible_fraction);
}

// ---- demos ----

struct DemosArgs {
  ModelArgs model;
  std::string task;
  std::string output;
  SimDemosOptions options;
};

void RunDemos(const DemosArgs& args) {
  args.options.Check();
  const SimTask task = ReadTask(args.task);
  CheckOutputFolder("-o", args.output, {args.model.model, args.task, task.motion_path});
  std::unique_ptr<SimModel> model = SimModel::Load(args.model.model, args.model.options);
  ProgressBar progress;
  const SimDemosSummary summary = RunSimulateDemos(model.get(), task, args.output, args.options, &progress);
  double max_ik_error_m = 0;
  for (const SimDemoResult& d : summary.demos) max_ik_error_m = std::max(max_ik_error_m, d.ik_error_m);
  Log("simulate demos", fmt::format("{} of {} passed the task's success test ({} kept from an earlier run); largest "
                                    "inverse-kinematics error {:.2g} mm",
                                    summary.succeeded, summary.demos.size(), summary.kept, 1000 * max_ik_error_m));
  fmt::print("wrote {}: {} (index.json for p4d train, demos.json)\n", args.output,
             Count(summary.demos.size(), "demonstration"));
}

}  // namespace

void AddSimulateCommand(CLI::App* app) {
  CLI::App* simulate = app->add_subcommand(
      "simulate", "MuJoCo scenes: scripted demonstrations, rendered RGB-D episodes, ground-truth point tracks.");
  simulate->require_subcommand(1);

  {
    auto args = std::make_shared<ScriptArgs>();
    CLI::App* sub = simulate->add_subcommand(
        "script", "Run a motion script (joint keyframes, kinematic grasps) on a model and write its states as CSV.");
    AddModelOptions(sub, &args->model);
    sub->add_option("SCRIPT", args->script, "Motion script (YAML, docs/formats.md)")->required();
    sub->add_option("-o,--output", args->output, "Output states CSV: rows [time, qpos, qvel]")->required();
    sub->callback([args] { RunScript(*args); });
  }
  {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* sub = simulate->add_subcommand(
        "render", "Render the model's cameras over a state sequence into an episode folder (RGB, depth, masks, rig).");
    AddModelOptions(sub, &args->model);
    sub->add_option("STATES", args->states,
                    "States: CSV or HDF5 rows [time, qpos, qvel] (robomimic) or qpos rows")->required();
    sub->add_option("-o,--output", args->output, "Output episode folder (new, or one to resume)")->required();
    sub->add_option("--summary", args->summary, "Summary JSON (default: <episode>/render_summary.json)");
    AddOptionFlags(sub, &args->options);
    sub->callback([args] { RunRender(*args); });
  }
  {
    auto args = std::make_shared<DemosArgs>();
    CLI::App* sub = simulate->add_subcommand(
        "demos", "Scripted demonstrations of a task from randomised initial states: rendered episodes with "
                 "ground-truth tracks, proprio and actions, and an index for p4d train.");
    AddModelOptions(sub, &args->model);
    sub->add_option("TASK", args->task, "Task file (YAML, docs/formats.md)")->required();
    sub->add_option("-o,--output", args->output, "Output folder (new, or one to resume or extend)")->required();
    AddOptionFlags(sub, &args->options);
    sub->callback([args] { RunDemos(*args); });
  }
  {
    auto args = std::make_shared<TracksArgs>();
    CLI::App* sub = simulate->add_subcommand(
        "tracks", "Ground-truth point tracks: sample surface points in a cube, replay the states, per-camera "
                  "visibility from rendered depth and segmentation.");
    AddModelOptions(sub, &args->model);
    sub->add_option("STATES", args->states,
                    "States: CSV or HDF5 rows [time, qpos, qvel] (robomimic) or qpos rows")->required();
    sub->add_option("-o,--output", args->output, "Output tracks file (HDF5)")->required();
    sub->add_option("--summary", args->summary, "Summary JSON (default: <output>.summary.json)");
    AddOptionFlags(sub, &args->options);
    sub->callback([args] { RunTracks(*args); });
  }
}

}  // namespace p4d::cli
