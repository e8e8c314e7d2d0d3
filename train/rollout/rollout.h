// `p4d rollout`: closed-loop evaluation of an exported policy (train/policy.h, policy.pt) in MuJoCo, on CPU.
//
// Each episode starts from a randomised initial state of the task (tracks/sim/sim_task.h), drawn from the seed with
// another salt than the demonstrations', so `--seed 0` here and in `p4d simulate demos` give different states.
// Every `execute_steps` frames the policy sees the rendered images of its cameras (at the demonstrations' size; the
// policy resizes them to its input) and the robot joint positions, and predicts an action chunk; the first
// execute_steps actions (the next frame's joint positions) are applied kinematically, with the task's grasp rule —
// the one the scripted demonstrations use. An episode succeeds when the task's success test holds while nothing
// is grasped, and ends then or after rollout_duration_factor × the demonstration's duration.
//
// Outputs (atomic): OUT/rollouts.json (options, per-episode results, success rate with its 95 % Wilson interval)
// and OUT/rollouts.mp4 (the first video_episodes episodes, the policy's first camera, H.264 or MJPEG .avi).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_task.h"

namespace p4d {

struct RolloutOptions {
  int episodes = 20;      // rollout episodes
  uint64_t seed = 0;      // seed of the initial states
  int execute_steps = 4;  // actions of each predicted chunk applied before the policy is asked again
  int width = 128;        // rendered image size (use the demonstrations'), pixels
  int height = 96;
  int video_episodes = 3;  // episodes in the video, 0 = no video
  int threads = 0;         // torch threads, 0 = torch's default

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"episodes", &episodes, "Rollout episodes, [1, 100000]", Between(1, 100000)});
    visit(Field<uint64_t>{"seed", &seed, "Seed of the randomised initial states"});
    visit(Field<int>{"execute_steps", &execute_steps,
                     "Actions of each predicted chunk applied before the next prediction, [1, 1000] (at most H)",
                     Between(1, 1000)});
    visit(Field<int>{"width", &width, "Rendered image width, pixels (the demonstrations'), [16, 4096]",
                     Between(16, 4096)});
    visit(Field<int>{"height", &height, "Rendered image height, pixels, [16, 4096]", Between(16, 4096)});
    visit(Field<int>{"video_episodes", &video_episodes, "Episodes in rollouts.mp4, [0, 1000] (0 = none)",
                     Between(0, 1000)});
    visit(Field<int>{"threads", &threads, "Torch threads, 0 = torch's default, [0, 256]", Between(0, 256)});
  }
  void Check() const { CheckFields(*this, "RolloutOptions"); }
};

struct RolloutEpisode {
  uint64_t seed = 0;
  bool success = false;
  int frames = 0;            // frames run
  double final_measure = 0;  // the success test's distance at the end (metres, or outside the joint range)
  int grasps = 0;            // grasps the rule started
};

struct RolloutSummary {
  std::vector<RolloutEpisode> episodes;
  int successes = 0;
  double success_rate = 0;
  double ci_low = 0, ci_high = 0;  // 95 % Wilson score interval
  double ms_per_step = 0;          // per policy query (render + forward)
  std::string video;               // path written, empty without
};

// Wilson score interval for `successes` of `trials` at z = 1.96.
void WilsonInterval(int successes, int trials, double* low, double* high);

// Loads policy.pt and runs the episodes. Throws InputError naming the policy file for a file that is no P4D
// policy, a camera the model lacks, or proprio / action widths that differ from the task's robot joints.
RolloutSummary RunRollout(const std::string& policy_path, SimModel* model, const SimTask& task,
                          const std::string& out_folder, const RolloutOptions& options, Progress* progress);

}  // namespace p4d
