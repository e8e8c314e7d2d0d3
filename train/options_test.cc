// The training options' field lists: Check() messages and the JSON a checkpoint stores (its keys must not change, or
// checkpoints written before no longer resume).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/test_util.h"
#include "train/train.h"
#include "train/windows.h"

namespace p4d {
namespace {

TEST(WindowOptions, ChecksRangesFromTheFieldList) {
  WindowOptions options;
  options.Check();
  options.num_points = 0;
  EXPECT_INPUT_ERROR(options.Check(), "WindowOptions.num_points = 0 (must be in [1, 100000])");
  options.num_points = 1;
  options.image_height = 2000;
  EXPECT_INPUT_ERROR(options.Check(), "WindowOptions.image_height = 2000 (must be in [8, 1024])");
}

TEST(TrainOptions, ChecksRangesAndCrossFieldRules) {
  TrainOptions options;
  options.Check();
  options.windows.horizon = 0;
  EXPECT_INPUT_ERROR(options.Check(), "WindowOptions.horizon = 0 (must be in [1, 1000])");
  options.windows.horizon = 8;
  options.learning_rate = 0;
  EXPECT_INPUT_ERROR(options.Check(), "TrainOptions.learning_rate = 0 (must be in (0, 1])");
  options.learning_rate = 1e-3;
  options.hidden_dim = 130;
  EXPECT_INPUT_ERROR(options.Check(), "TrainOptions.hidden_dim = 130 (must be divisible by num_heads = 4)");
  options.hidden_dim = 128;
  options.threads = -1;
  EXPECT_INPUT_ERROR(options.Check(), "TrainOptions.threads = -1 (must be in [0, 256] (0 = torch's default))");
}

TEST(TrainBenchOptions, ChecksRangesAndHeads) {
  TrainBenchOptions options;
  options.Check();
  options.repetitions = 0;
  EXPECT_INPUT_ERROR(options.Check(), "TrainBenchOptions.repetitions = 0 (must be >= 1)");
  options.repetitions = 1;
  options.hidden_dim = 30;
  EXPECT_INPUT_ERROR(options.Check(), "TrainBenchOptions.hidden_dim = 30 (must be divisible by the policy's");
}

// The keys and values of the options JSON as checkpoints before the field lists stored it.
TEST(TrainOptions, JsonKeepsTheCheckpointKeys) {
  TrainOptions options;
  options.windows.seed = 7;
  options.windows.point_set = PointSet::kScene;
  options.windows.target = DisplacementTarget::kGoal;
  options.windows.cameras = {"front"};
  options.seed = 3;
  options.point_head = false;
  const nlohmann::json expected = {
      {"num_points", 256},      {"horizon", 8},           {"window_seed", 7},      {"point_set", "scene"},
      {"target", "goal"},        {"track_2d_camera", ""},  {"hidden_points", "auto"},
      {"cameras", {"front"}},    {"image_width", 64},      {"image_height", 48},    {"hidden_dim", 128},
      {"num_layers", 2},         {"num_heads", 4},         {"point_head", false},   {"expert", false},
      {"point_input", true},     {"steps", 600},           {"batch_size", 8},       {"learning_rate", 1e-3},
      {"weight_decay", 1e-4},    {"max_grad_norm", 1.0},   {"point_loss_weight", 1.0},
      {"point_unit", 0.01},      {"seed", 3},              {"checkpoint_every", 50}, {"threads", 0},
      {"validation_fraction", 0.2}, {"validation_every", 50},   {"validation_windows", 256}};
  const nlohmann::json json = options;
  EXPECT_EQ(json.dump(), expected.dump());
}

}  // namespace
}  // namespace p4d
