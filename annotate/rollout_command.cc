// p4d rollout POLICY.pt SCENE TASK: closed-loop evaluation of an exported policy in MuJoCo (train/rollout/rollout.h).
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "annotate/cli_common.h"
#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "core/error.h"
#include "train/rollout/rollout.h"

namespace p4d::cli {
namespace {
namespace fs = std::filesystem;

struct RolloutArgs {
  std::string policy;
  std::string model;
  std::string task;
  std::string output;
  SimModelOptions model_options;
  RolloutOptions options;
};

void RunRolloutCommand(const RolloutArgs& args) {
  args.options.Check();
  const SimTask task = ReadTask(args.task);
  CheckOutputFolder("-o", args.output, {args.policy, args.model, args.task, task.motion_path});
  std::unique_ptr<SimModel> model = SimModel::Load(args.model, args.model_options);
  ProgressBar progress;
  const RolloutSummary s = RunRollout(args.policy, model.get(), task, args.output, args.options, &progress);
  nlohmann::json episodes = nlohmann::json::array();
  for (const RolloutEpisode& e : s.episodes) {
    episodes.push_back({{"seed", e.seed},
                        {"success", e.success},
                        {"frames", e.frames},
                        {"final_measure", e.final_measure},
                        {"grasps", e.grasps}});
  }
  WriteSummary({{"command", CommandLine()},
                {"policy", args.policy},
                {"model", args.model},
                {"task", args.task},
                {"options", OptionsJson(args.options)},
                {"successes", s.successes},
                {"episodes_run", s.episodes.size()},
                {"success_rate", s.success_rate},
                {"success_rate_ci95", {s.ci_low, s.ci_high}},
                {"ms_per_step", s.ms_per_step},
                {"video", s.video.empty() ? "" : fs::path(s.video).filename().string()},
                {"episodes", episodes}},
               (fs::path(args.output) / "rollouts.json").string());
  Log("rollout", fmt::format("{} of {} episodes succeeded: {:.0f} % (95 % interval {:.0f}-{:.0f} %); {:.0f} ms per "
                             "policy step",
                             s.successes, s.episodes.size(), 100 * s.success_rate, 100 * s.ci_low, 100 * s.ci_high,
                             s.ms_per_step));
  fmt::print("wrote {}/rollouts.json{}\n", args.output,
             s.video.empty() ? "" : ", " + fs::path(s.video).filename().string());
}

}  // namespace

void AddRolloutCommand(CLI::App* app) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* sub = app->add_subcommand(kTorchCommands[2].name, kTorchCommands[2].description);
  sub->add_option("POLICY", args->policy, "Exported policy (OUT/policy.pt of p4d train)")->required();
  sub->add_option("MODEL", args->model, "MJCF scene (.xml), the demonstrations'")->required();
  sub->add_option("TASK", args->task, "Task file (YAML, docs/formats.md)")->required();
  sub->add_option("-o,--output", args->output, "Output folder: rollouts.json, rollouts.mp4")->required();
  AddOptionFlags(sub, &args->model_options);
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunRolloutCommand(*args); });
}

}  // namespace p4d::cli
