// Internal to train/: the pieces of the training step, shared by RunTrain, the benchmark and the tests.
#pragma once

#include <vector>

#include <torch/torch.h>

#include "train/policy_internal.h"
#include "train/train.h"
#include "train/windows.h"

namespace p4d {

// A batch of windows as tensors: images uint8 [B,C,3,h,w], proprio [B,P] raw, actions [B,H,A] normalised with the
// policy's statistics, action_mask [B,H], points [B,N,D] raw, targets [B,H,N,D] in point units, target_mask [B,H,N].
struct Batch {
  torch::Tensor images, proprio, actions, action_mask, points, targets, target_mask;
};
Batch MakeBatch(const WindowDataset& dataset, const std::vector<int>& indices, const Policy& policy,
                double point_unit);

// The windows of step `step`: uniform with replacement, a function of (seed, step) alone.
std::vector<int> BatchIndices(uint64_t seed, int step, int batch_size, int num_windows);

// Masked L1 (mean over the counted values); mask has the shape of prediction without its last dimension.
torch::Tensor MaskedL1(const torch::Tensor& prediction, const torch::Tensor& target, const torch::Tensor& mask);

struct Losses {
  torch::Tensor action, point, total;  // point is 0 without the head
  torch::Tensor zero_point;            // the zero-displacement predictor's point loss on the batch (no gradient)
};
struct Predictions {
  torch::Tensor actions;        // [B,H,A] normalised
  torch::Tensor displacements;  // [B,H,N,D] (or [B,1,N,D] pooled) in point units; undefined without the head
};
Predictions Predict(const Policy& policy, const Batch& batch);
Losses Forward(const Policy& policy, const Batch& batch, double point_loss_weight);

// Sets the policy's normalisation buffers from the dataset (docs/training.md).
void SetNormalisation(const WindowDataset& dataset, Policy* policy);

// The policy architecture for a dataset and training options.
PolicyConfig ConfigFor(const WindowDataset& dataset, const TrainOptions& options);

}  // namespace p4d
