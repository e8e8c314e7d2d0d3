// `p4d train`: the minimal Pri4R training loop over tracks files and their episodes (libtorch, CPU).
//
// Trains the policy of train/policy.h — L = L_act + ω_pt · L_pt with L_act the masked L1 on normalised actions
// (padded steps do not count) and L_pt the masked L1 on displacements in units of `point_unit` (train/windows.h
// says which displacements count) — with AdamW on batches of windows drawn uniformly with replacement; the batch
// of step s is a function of (seed, s) alone, so a resumed run draws what an uninterrupted one would.
//
// Validation: validation_fraction of the episodes (rounded, at least one episode left for training; none with one
// episode), chosen with the seed, are held out; every validation_every steps and at the end the action and point
// losses are measured on up to validation_windows of their windows (evenly spaced). Every point loss is reported
// next to the zero-displacement predictor's (ΔP̂ = 0) on the same windows and mask: a head that learned "nothing
// moves" scores the same as it.
//
// Outputs in the output folder (each written atomically):
//   losses.csv     step, total, action, point, zero_point (the batch's), val_action, val_point, val_zero_point
//                  (empty on steps without validation); point is 0 without the head (zero_point is the targets'
//                  scale either way)
//   losses.png     the curves, log scale
//   checkpoint/    model.pt (TorchScript archive of the training modules, config and options as attributes),
//                  optimizer.pt, losses.pt; replaced as a whole every checkpoint_every steps and at the end
//   policy.pt      the inference policy without the head (TorchScript: forward(images, proprio) -> actions)
// A folder with a checkpoint resumes from it when started again with the same options (steps may grow);
// other options are an InputError naming the first differing field.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/options.h"
#include "core/progress.h"
#include "train/windows.h"

namespace p4d {

struct TrainOptions {
  WindowOptions windows;  // its own field list (the CLI prefixes its flags with window-)
  // Architecture (train/policy.h).
  int hidden_dim = 128;     // d, divisible by num_heads (the head's cost grows with B·H·N_p·d²)
  int num_layers = 2;       // transformer blocks
  int num_heads = 4;        // attention heads
  bool point_head = true;   // false: train the baseline without the point-track head
  bool expert = false;      // the head's z_t from the π-style embedding module
  bool point_input = true;  // false: the head does not see P_t
  // Optimisation.
  int steps = 600;                 // optimiser steps in total
  int batch_size = 8;              // windows per step
  double learning_rate = 1e-3;     // AdamW
  double weight_decay = 1e-4;      // AdamW
  double max_grad_norm = 1.0;      // gradient clipping
  double point_loss_weight = 1.0;  // ω_pt
  double point_unit = 0.01;        // displacement unit of the head (metres in 3D: cm; image sides in 2D)
  uint64_t seed = 0;               // seed of the initial weights and of the batches
  int checkpoint_every = 50;       // steps between checkpoints
  double validation_fraction = 0.2;  // share of the episodes held out for validation, [0, 0.9]
  int validation_every = 50;         // steps between validation passes (and one at the end)
  int validation_windows = 256;      // at most this many validation windows per pass, evenly spaced
  int threads = 0;                 // torch intra-op threads, 0 = torch's default

  // The fields but `windows`, with their meaning, unit and range (core/options.h): Check(), the CLI flags and the
  // JSON.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  // windows.Check(), then InputError "TrainOptions.<field> = <value> (<rule>)" for a value out of range or
  // hidden_dim not divisible by num_heads.
  void Check() const;
};

template <typename Visit>
void TrainOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"hidden_dim", &hidden_dim, "d, [8, 4096], divisible by --num-heads", Between(8, 4096)});
  visit(Field<int>{"num_layers", &num_layers, "Transformer blocks, [1, 16]", Between(1, 16)});
  visit(Field<int>{"num_heads", &num_heads, "Attention heads, [1, 64]", Between(1, 64)});
  visit(Field<bool>{"point_head", &point_head,
                    "Train the point-track head next to the policy; --no- trains the baseline without it"});
  visit(Field<bool>{"expert", &expert, "z_t for the head from the pi-style embedding module (learnable queries)"});
  visit(Field<bool>{"point_input", &point_input, "The head sees P_t; --no- hides it (ablation)"});
  visit(Field<int>{"steps", &steps, "Optimiser steps in total, [1, 10^7]", Between(1, 1e7)});
  visit(Field<int>{"batch_size", &batch_size, "Windows per step, [1, 4096]", Between(1, 4096)});
  visit(Field<double>{"learning_rate", &learning_rate, "AdamW learning rate, (0, 1]", AboveUpTo(0, 1)});
  visit(Field<double>{"weight_decay", &weight_decay, "AdamW weight decay, [0, 1]", Between(0, 1)});
  visit(Field<double>{"max_grad_norm", &max_grad_norm, "Gradient clipping norm, > 0", Above(0)});
  visit(Field<double>{"point_loss_weight", &point_loss_weight, "omega_pt, weight of the point loss, >= 0",
                      AtLeast(0)});
  visit(Field<double>{"point_unit", &point_unit,
                      "Displacement unit of the head (metres in 3D, image sides in 2D), > 0", Above(0)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the initial weights and the batches"});
  visit(Field<int>{"checkpoint_every", &checkpoint_every, "Steps between checkpoints, >= 1", AtLeast(1)});
  visit(Field<double>{"validation_fraction", &validation_fraction,
                      "Share of the episodes held out for validation (rounded; none with one episode), [0, 0.9]",
                      Between(0, 0.9)});
  visit(Field<int>{"validation_every", &validation_every, "Steps between validation passes, >= 1", AtLeast(1)});
  visit(Field<int>{"validation_windows", &validation_windows, "Validation windows per pass (evenly spaced), >= 1",
                   AtLeast(1)});
  visit(Field<int>{"threads", &threads, "Torch threads, 0 = torch's default, [0, 256]",
                   Between(0, 256, "0 = torch's default")});
}

// Everything a run is judged by; the CLI writes it as summary.json.
struct TrainSummary {
  int num_episodes = 0;
  int num_windows = 0;
  std::vector<int> distinct_tracks;  // per episode: distinct track identities among the N_p used
  int start_step = 0;                // 0, or the checkpoint step a resumed run started from
  int steps = 0;                     // total steps reached
  int64_t parameters_backbone = 0;   // the exported policy's parameters
  int64_t parameters_head = 0;       // point head (and embedding module), 0 without
  // Mean losses over the first and the last min(10, steps) steps of the whole run (resumed runs included), and the
  // zero-displacement predictor's point loss on the same batches.
  double first_action_loss = 0, first_point_loss = 0, last_action_loss = 0, last_point_loss = 0;
  double first_zero_point_loss = 0, last_zero_point_loss = 0;
  std::vector<std::string> validation_episodes;  // the held-out episodes (empty: no validation)
  int validation_windows = 0;                    // windows of each validation pass
  // The final policy on up to validation_windows training windows (evenly spaced; a steadier figure than the last
  // batches): point L1 and the zero predictor's.
  double final_train_point_loss = 0, final_train_zero_point_loss = 0;
  // The last validation pass (NaN without validation): action and point L1, the zero predictor's point L1.
  double validation_action_loss = 0, validation_point_loss = 0, validation_zero_point_loss = 0;
  double seconds = 0;        // training loop wall time this run
  double ms_per_step = 0;    // this run
};
void to_json(nlohmann::json& json, const TrainSummary& summary);
// One flat object, driven by the field lists (the checkpoint's options_json, summary.json's options): the
// TrainOptions fields, then the WindowOptions fields under their own names, or window_<name> where TrainOptions has
// a field of that name (window_seed); enums as their choices' names.
void to_json(nlohmann::json& json, const TrainOptions& options);

TrainSummary RunTrain(const std::vector<WindowSource>& sources, const std::string& out_folder,
                      const TrainOptions& options, Progress* progress);

// `p4d bench train`: timings of one training step on the current thread settings.
struct TrainBenchOptions {
  int batch_size = 32;    // B
  int horizon = 8;        // H
  int num_points = 1024;  // N_p
  int hidden_dim = 256;   // d
  int repetitions = 5;    // timed repetitions (median reported)
  int threads = 1;        // torch intra-op threads (1 = the per-core figure)
  uint64_t seed = 0;
  std::vector<WindowSource> sources;  // optional: also time dataset windows per second on these episodes

  // The fields but `sources` (core/options.h): Check() and the JSON.
  template <typename Visit>
  void VisitFields(Visit&& visit);
  // InputError "TrainBenchOptions.<field> = <value> (<rule>)" for a value out of range or hidden_dim not divisible
  // by the policy's attention heads.
  void Check() const;
};

template <typename Visit>
void TrainBenchOptions::VisitFields(Visit&& visit) {
  visit(Field<int>{"batch_size", &batch_size, "B, windows per step, >= 1", AtLeast(1)});
  visit(Field<int>{"horizon", &horizon, "H, steps of the action chunk, >= 1", AtLeast(1)});
  visit(Field<int>{"num_points", &num_points, "N_p, points per window, >= 1", AtLeast(1)});
  visit(Field<int>{"hidden_dim", &hidden_dim, "d, >= 8, divisible by the attention heads", AtLeast(8)});
  visit(Field<int>{"repetitions", &repetitions, "Timed repetitions (the median is reported), >= 1", AtLeast(1)});
  visit(Field<int>{"threads", &threads, "Torch threads (1 = the per-core figure), [1, 256]", Between(1, 256)});
  visit(Field<uint64_t>{"seed", &seed, "Seed of the weights and the random batch"});
}

struct TrainBenchResult {
  double backbone_ms = 0;      // backbone forward + action loss + its backward, per step
  double head_ms = 0;          // point head forward + loss + backward, per step
  double step_ms = 0;          // whole step including the optimiser
  double head_share = 0;       // head_ms / step_ms
  double head_gflop = 0;       // multiply-adds × 2 of the head's forward + backward (3 × forward)
  double matmul_ms = 0;        // one float32 matmul of the same FLOPs
  double head_to_matmul = 0;   // head_ms / matmul_ms
  double windows_per_s = 0;    // dataset Get() rate, 0 without sources
};
TrainBenchResult RunTrainBenchmark(const TrainBenchOptions& options);

}  // namespace p4d
