// `p4d simulate demos`: N scripted demonstrations of a task (sim_task.h) from randomised initial states, each a
// complete training episode.
//
// OUT/demo_NNNN/ holds states.csv, the rendered episode (rgb/, depth/, mask/, rig.yaml, proprio.csv = robot joint
// positions, actions.csv = the next frame's robot joint positions; sim_episode.h) and gt_tracks.h5 (ground truth,
// sim_tracks.h). OUT/index.json lists the demonstrations in the layout of a `p4d batch` index, so that
// `p4d train OUT/index.json` trains on them; OUT/demos.json gives each one's seed, initial state, inverse
// kinematics error and whether it passed the task's own success test (a demonstration that fails it is counted
// and left out of the index).
//
// Demonstration i uses the seed SplitMix64 mix of (seed, i): adding demonstrations keeps the earlier ones. A
// demonstration folder with its gt_tracks.h5 is complete and kept when the run is started again.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "tracks/sim/sim_model.h"
#include "tracks/sim/sim_task.h"

namespace p4d {

struct SimDemosOptions {
  int count = 10;                    // demonstrations
  uint64_t seed = 0;                 // seed of the initial states
  int width = 128;                   // rendered image width, pixels (twice the policy's 64 x 48 input by default)
  int height = 96;                   // rendered image height, pixels
  std::vector<std::string> cameras;  // model cameras rendered, empty = all
  int num_points = 1024;             // ground-truth tracks per demonstration
  std::array<double, 3> cube_center_m = {-0.1, 0, 0.25};  // the cube the ground-truth points are sampled in
  double cube_side_m = 1.2;

  template <typename Visit>
  void VisitFields(Visit&& visit) {
    visit(Field<int>{"count", &count, "Demonstrations, [1, 100000]", Between(1, 100000)});
    visit(Field<uint64_t>{"seed", &seed, "Seed of the randomised initial states"});
    visit(Field<int>{"width", &width, "Rendered image width, pixels, [16, 4096]", Between(16, 4096)});
    visit(Field<int>{"height", &height, "Rendered image height, pixels, [16, 4096]", Between(16, 4096)});
    visit(Field<std::vector<std::string>>{"cameras", &cameras, "Model cameras rendered (default all)"});
    visit(Field<int>{"num_points", &num_points, "Ground-truth tracks per demonstration, [1, 100000]",
                     Between(1, 100000)});
    visit(Field<std::array<double, 3>>{"cube_center_m", &cube_center_m,
                                       "Centre of the cube the ground-truth points are sampled in, metres"});
    visit(Field<double>{"cube_side_m", &cube_side_m, "Side of that cube, metres, > 0", Above(0)});
  }
  void Check() const { CheckFields(*this, "SimDemosOptions"); }
};

struct SimDemoResult {
  std::string name;  // demo_NNNN
  uint64_t seed = 0;
  bool success = false;        // the task's success test at the last frame
  double success_measure = 0;  // distance to the goal (m) or outside the joint range
  double ik_error_m = 0;       // largest remaining inverse-kinematics position error
  int frames = 0;
  bool kept = false;  // complete from an earlier run
};

struct SimDemosSummary {
  std::vector<SimDemoResult> demos;
  int succeeded = 0;
  int kept = 0;
};

// The seed of demonstration `index` (and, with another salt, of rollout episodes: train/rollout.h).
uint64_t EpisodeSeed(uint64_t seed, int index, uint64_t salt);
inline constexpr uint64_t kDemoSeedSalt = 0xD3E0ull;

SimDemosSummary RunSimulateDemos(SimModel* model, const SimTask& task, const std::string& out_folder,
                                 const SimDemosOptions& options, Progress* progress);

}  // namespace p4d
