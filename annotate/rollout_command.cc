// p4d rollout POLICY.pt SCENE TASK: closed-loop evaluation of an exported policy in MuJoCo (train/rollout/rollout.h).
// The flags; the command runs in p4d-train (annotate/torch_commands.h).
#include <CLI/CLI.hpp>

#include "annotate/commands.h"
#include "annotate/option_flags.h"
#include "annotate/torch_commands.h"

namespace p4d::cli {

void AddRolloutCommand(CLI::App* app) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* sub = app->add_subcommand(
      "rollout",
      "Run an exported policy (policy.pt) closed-loop in MuJoCo from randomised initial states of a task: "
      "success rate with a 95 % interval, per-episode results, a video.");
  sub->add_option("POLICY", args->policy, "Exported policy (OUT/policy.pt of p4d train)")->required();
  sub->add_option("MODEL", args->model, "MJCF scene (.xml), the demonstrations'")->required();
  sub->add_option("TASK", args->task, "Task file (YAML, docs/formats.md)")->required();
  sub->add_option("-o,--output", args->output, "Output folder: rollouts.json, rollouts.mp4")->required();
  AddOptionFlags(sub, &args->model_options);
  AddOptionFlags(sub, &args->options);
  sub->callback([args] { RunRolloutCommand(*args); });
}

}  // namespace p4d::cli
