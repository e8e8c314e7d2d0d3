// The architecture of the minimal Pri4R policy: what a checkpoint is and what the exported policy computes.
//
// Backbone (kept at inference): each observation camera's image (uint8 RGB, image_width × image_height) goes
// through a 4-layer strided CNN whose last feature map becomes tokens (one per cell, with a learned position per
// camera and cell); the normalised proprioception becomes one token; H learned action-query tokens follow; a
// pre-norm transformer (num_layers blocks of multi-head self-attention and a ReLU MLP of width 2d) runs over all
// of them. The final hidden states of the H action queries are z_t (H × d) — backbone-centric integration, as
// OpenVLA-OFT — and an action MLP (d → d → A) maps them to the action chunk.
//
// Point-track head (training only, dropped from the exported policy): a point MLP (D → d → d) embeds the
// normalised P_t (N_p × D) into e_t; z_t broadcast over points and e_t over the horizon are concatenated and a
// fusion MLP (2d → d → d → D) predicts ΔP̂ (H × N_p × D) in units of point_unit. Without point_input (the
// ablation) e_t is a learned embedding per point slot (N_p × d), so that points still get different predictions.
// With pool_horizon (the goal-only target) z_t is mean-pooled over the horizon first and ΔP̂ has one slot
// (1 × N_p × D), compared with the terminal displacement. The first fusion layer is applied
// to the two halves separately and summed, which is the same function as applying it to the concatenation
// without materialising the [H, N_p, 2d] tensor. With `expert`, z_t for the head comes instead from an embedding
// module (π-style): H learned queries cross-attending over the backbone's image and proprio output tokens.
//
// Inputs and outputs of the exported TorchScript policy (`forward(images, proprio) -> actions`):
// images uint8 [B, C, 3, h, w] (cameras in the order of `cameras`), proprio float32 [B, P] (raw units, P may be
// 0), actions float32 [B, H, A] in raw units (normalisation statistics are buffers of the module). Images of
// another size are resized inside (area averaging, as training's resize); a wrong camera count, channel count or
// proprio width is an error naming the expected shape. The module's attributes `cameras` (names, in input order),
// `image_width`, `image_height` and `config_json` say what it expects.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace p4d {

struct PolicyConfig {
  std::vector<std::string> cameras;  // observation cameras, in input order (C = size, >= 1)
  int image_width = 64;              // observation image size, pixels, [8, 1024]
  int image_height = 48;
  int proprio_dim = 0;   // P, >= 0
  int action_dim = 0;    // A, >= 1
  int horizon = 8;       // H, [1, 1000]
  int hidden_dim = 256;  // d, divisible by num_heads, [8, 4096]
  int num_layers = 2;    // transformer blocks, [1, 16]
  int num_heads = 4;     // attention heads, [1, 64]
  int point_dim = 3;     // D: 3 (world) or 2 (tracks projected into one camera)
  bool point_head = true;   // false: the baseline policy without the point-track head
  bool expert = false;      // z_t for the head from the π-style embedding module instead of the action queries
  bool point_input = true;  // false: the head does not see P_t (ablation): learned per-point embeddings instead
  int num_points = 256;     // N_p: the number of per-point embeddings without point_input, [1, 100000]
  bool pool_horizon = false;  // z mean-pooled over the horizon before the head (the goal-only target, one slot)

  void Check() const;
  // Conv feature map size, tokens per camera.
  int feature_width() const;
  int feature_height() const;
};

void to_json(nlohmann::json& json, const PolicyConfig& config);
// Throws InputError("<where>: config.<field>: ...") for missing or wrongly typed fields.
PolicyConfig PolicyConfigFromJson(const nlohmann::json& json, const std::string& where);

}  // namespace p4d
