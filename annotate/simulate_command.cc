// p4d simulate {script, render, tracks}: MuJoCo scenes -> state sequences, rendered episodes, ground-truth tracks.
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "core/error.h"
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
  sub->add_option("--asset-root", args->options.asset_roots,
                  "Folder searched for mesh / texture files the model names but that are not there (repeatable)");
  sub->add_option("--demo", args->options.demo, "robomimic HDF5: demo index N of data/demo_N, >= 0")
      ->capture_default_str();
}

void AddFrameOptions(CLI::App* sub, SimFrameOptions* o) {
  sub->add_option("--first-state", o->first_state, "Index of the first state used, >= 0")->capture_default_str();
  sub->add_option("--state-stride", o->state_stride, "Use every k-th state, >= 1")->capture_default_str();
  sub->add_option("--max-frames", o->max_frames, "At most this many frames, 0 = all")->capture_default_str();
}

void AddRenderOptions(CLI::App* sub, SimRenderOptions* o) {
  sub->add_option("--width", o->width, "Image width, pixels, [16, 4096]")->capture_default_str();
  sub->add_option("--height", o->height, "Image height, pixels, [16, 4096]")->capture_default_str();
  sub->add_option("--geom-groups", o->geom_groups, "MuJoCo geom groups drawn, each in [0, 5]")
      ->capture_default_str();
  sub->add_option("--depth-scale-m", o->depth_scale_m, "Metres per unit of the 16-bit depth PNGs, (0, 0.01]")
      ->capture_default_str();
}

void AddLabelOptions(CLI::App* sub, SimLabelOptions* o) {
  sub->add_option("--robot-root-body", o->robot_root_body, "The robot is this body's subtree (name)");
  sub->add_option("--robot-prefix", o->robot_prefix, "Bodies whose names start with this are robot too");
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
                         {"sensor_model", args.options.sensor.enabled()}};
  WriteSummary(json, args.summary.empty() ? (fs::path(args.output) / "render_summary.json").string() : args.summary);
  fmt::print("wrote episode {} ({} cameras x {} frames, {}x{}; {} frames rendered now, {:.1f} ms per view)\n",
             args.output, summary.cameras.size(), summary.num_frames, args.options.render.width,
             args.options.render.height, summary.frames_rendered, summary.ms_per_render);
}

// ---- tracks ----

struct TracksArgs {
  ModelArgs model;
  std::string states;
  std::string output;
  std::string summary;
  SimTracksOptions options;
};

nlohmann::json TracksOptionsJson(const SimTracksOptions& o) {
  const SimSamplingOptions& s = o.sampling;
  return {{"robot_root_body", o.labels.robot_root_body}, {"robot_prefix", o.labels.robot_prefix},
          {"first_state", o.frames.first_state}, {"state_stride", o.frames.state_stride},
          {"max_frames", o.frames.max_frames}, {"num_points", s.num_points}, {"seed", s.seed},
          {"cube_center_body", s.cube_center_body}, {"cube_center_m", s.cube_center_m},
          {"cube_side_m", s.cube_side_m}, {"robot_share", s.robot_share}, {"object_share", s.object_share},
          {"background_share", s.background_share}, {"candidates_per_point", s.candidates_per_point},
          {"sample_frame", s.sample_frame}, {"depth_tolerance_m", o.visibility.depth_tolerance_m},
          {"depth_tolerance_rel", o.visibility.depth_tolerance_rel}, {"width", o.render.width},
          {"height", o.render.height}, {"geom_groups", o.render.geom_groups},
          {"depth_scale_m", o.render.depth_scale_m}, {"cameras", o.cameras}};
}

void RunTracks(const TracksArgs& args) {
  args.options.Check();
  SimStateSequence states;
  std::unique_ptr<SimModel> model = LoadModelAndStates(args.model, args.states, &states);
  ProgressBar progress;
  SimTracksResult result = RunSimulateTracks(model.get(), states, args.options, &progress);
  const nlohmann::json options = TracksOptionsJson(args.options);
  result.tracks.metadata = {P4D_VERSION, CommandLine(), options.dump(), RigToYaml(result.rig), args.model.model};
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
  WriteSummary(json, args.summary.empty() ? DefaultSummaryPath(args.output) : args.summary);
  fmt::print("wrote {}: {} tracks x {} frames (robot {}, object {}, background {}); visible {:.1f} %\n", args.output,
             s.num_points, s.num_frames, s.points_per_label[2], s.points_per_label[3], s.points_per_label[1],
             100 * s.visible_fraction);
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
    SimEpisodeOptions& o = args->options;
    AddRenderOptions(sub, &o.render);
    AddFrameOptions(sub, &o.frames);
    AddLabelOptions(sub, &o.labels);
    sub->add_option("--camera", o.cameras, "Model camera to render (repeatable; default all)");
    sub->add_option("--image-format", o.image_format, "Colour images: png or jpg")->capture_default_str();
    sub->add_option("--jpeg-quality", o.jpeg_quality, "JPEG quality, [1, 100]")->capture_default_str();
    sub->add_option("--depth-noise-at-1m-m", o.sensor.depth_noise_at_1m_m,
                    "Depth noise std. dev. at 1 m, metres, grows with depth^2, [0, 0.1] (0 = off)")
        ->capture_default_str();
    sub->add_option("--depth-edge-holes-px", o.sensor.depth_edge_holes_px,
                    "Depth removed this many pixels around depth edges, [0, 10] (0 = off)")
        ->capture_default_str();
    sub->add_option("--depth-edge-jump-m", o.sensor.depth_edge_jump_m, "Depth step that makes an edge, metres, > 0")
        ->capture_default_str();
    sub->add_option("--color-noise", o.sensor.color_noise, "Colour noise std. dev., 8-bit units, [0, 50] (0 = off)")
        ->capture_default_str();
    sub->add_option("--blur-sigma-px", o.sensor.blur_sigma_px, "Colour blur sigma, pixels, [0, 5] (0 = off)")
        ->capture_default_str();
    sub->add_option("--noise-seed", o.sensor.seed, "Seed of the sensor noise")->capture_default_str();
    sub->callback([args] { RunRender(*args); });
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
    SimTracksOptions& o = args->options;
    AddRenderOptions(sub, &o.render);
    AddFrameOptions(sub, &o.frames);
    AddLabelOptions(sub, &o.labels);
    sub->add_option("--camera", o.cameras, "Model camera used for visibility (repeatable; default all)");
    SimSamplingOptions& s = o.sampling;
    sub->add_option("--num-points", s.num_points, "Query points N_p, [1, 1000000]")->capture_default_str();
    sub->add_option("--seed", s.seed, "Seed of the point sampling")->capture_default_str();
    sub->add_option("--cube-center-body", s.cube_center_body, "Sampling cube centred on this body (e.g. robot base)");
    sub->add_option("--cube-center-m", s.cube_center_m, "Sampling cube centre x y z, world metres (no body given)")
        ->capture_default_str();
    sub->add_option("--cube-side-m", s.cube_side_m, "Sampling cube side, metres, > 0")->capture_default_str();
    sub->add_option("--robot-share", s.robot_share, "Share of points on the robot, >= 0")->capture_default_str();
    sub->add_option("--object-share", s.object_share, "Share of points on objects, >= 0")->capture_default_str();
    sub->add_option("--background-share", s.background_share, "Share of points on the background, >= 0")
        ->capture_default_str();
    sub->add_option("--candidates-per-point", s.candidates_per_point,
                    "Area-weighted candidates per point before farthest-point thinning, [1, 1000]")
        ->capture_default_str();
    sub->add_option("--sample-frame", s.sample_frame, "Frame at which the points are sampled (query frame), >= 0")
        ->capture_default_str();
    sub->add_option("--depth-tolerance-m", o.visibility.depth_tolerance_m,
                    "Visibility: rendered depth within this of the point's depth, metres, >= 0")
        ->capture_default_str();
    sub->add_option("--depth-tolerance-rel", o.visibility.depth_tolerance_rel,
                    "Visibility: plus this fraction of the depth, >= 0")
        ->capture_default_str();
    sub->callback([args] { RunTracks(*args); });
  }
}

}  // namespace p4d::cli
