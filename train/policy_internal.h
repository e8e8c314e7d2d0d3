// Internal to train/: the policy as TorchScript modules (libtorch stays out of the public headers).
//
// The modules are defined from TorchScript source generated for one PolicyConfig, so the trained network and the
// exported inference policy are the same code: the exported file is the backbone module itself, loadable with
// torch::jit::load in C++ or torch.jit.load in Python.
#pragma once

#include <cstdint>
#include <string>

#include <torch/script.h>

#include "train/policy.h"

namespace p4d {

struct Policy {
  PolicyConfig config;
  // Top-level module saved as the checkpoint: submodules "backbone" and (with a head) "point_head", and the
  // attribute "config_json".
  torch::jit::Module training;
  // Methods: encode(images, proprio) -> (z [B,H,d], context [B,S,d]); actions_normalized(z) -> [B,H,A];
  // forward(images, proprio) -> actions [B,H,A] in raw units. Buffers proprio_mean/std, action_mean/std.
  torch::jit::Module backbone;
  // forward(points [B,N,D] raw, z [B,H,d], context [B,S,d]) -> ΔP̂ [B,H,N,D] in point units. Buffers point_mean
  // [D], point_std [D]. Absent (is_null) without a head.
  torch::jit::Module point_head;
  bool has_head() const { return config.point_head; }
};

// Builds the modules with initial weights drawn from torch's generator seeded with `seed`: linear and conv weights
// uniform in ±1/sqrt(fan_in), biases 0, layer norms 1 and 0, positions and queries N(0, 0.02²); normalisation
// buffers mean 0, std 1.
Policy BuildPolicy(const PolicyConfig& config, uint64_t seed);

// Parameters (not buffers) of a module and its submodules.
int64_t CountParameters(const torch::jit::Module& module);

// Copies every parameter and buffer of `from` into the tensor of the same name of `to`. Throws InputError naming
// `where` and the tensor when a name is missing on either side or the shapes differ (a checkpoint of another
// architecture).
void CopyState(const torch::jit::Module& from, torch::jit::Module* to, const std::string& where);

// Loads a checkpoint (the saved `training` module) into `policy`, whose config must equal the one stored there, and
// returns the loaded module (for its other attributes). Throws InputError naming the file and the first differing
// config field, or the tensor that does not fit.
torch::jit::Module LoadCheckpointWeights(const std::string& path, Policy* policy);

}  // namespace p4d
