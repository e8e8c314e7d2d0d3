"""The Pri4R point-track head and its loss as PyTorch modules, to add to your own policy's training.

The same network as `p4d train`'s head (train/policy.h), parameter for parameter: a point MLP embeds the normalised
current points P_t [B, N, D] into e_t [B, N, d]; z_t [B, H, d] from the policy — the final hidden states of its H
action queries (backbone-centric integration, OpenVLA-OFT style) or, with `expert=True`, the output of H learned
queries cross-attending over the policy's other tokens (the pi-style embedding module) — is broadcast over the
points, e_t over the horizon, and a fusion MLP over [z; e] predicts the displacements ΔP̂ [B, H, N, D] in units of
`point_unit` (cm for world tracks in metres). The head is used in training only: L = L_act + ω_pt · L_pt, with L_pt
`masked_l1(head(z, P_t), ΔP / point_unit, target_mask)`; drop it at inference.

docs/training.md shows it in a training loop; `PointTrackHead.from_checkpoint` loads the head of a p4d checkpoint
(checkpoint/model.pt) and gives the libtorch head's outputs (tests/train_test.sh checks them equal).
"""
import json
import math
from typing import Optional

import torch
from torch import nn


def masked_l1(prediction: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean absolute error over the counted values: prediction and target [..., D], mask [...] (1 = counts).
    A prediction with one horizon slot ([B, 1, N, D], the goal-only head) is compared with every slot, of which the
    mask counts the last. As p4d train's loss: 0 when nothing counts."""
    weight = mask.unsqueeze(-1).to(prediction.dtype)
    return ((prediction - target).abs() * weight).sum() / (weight.sum() * prediction.size(-1)).clamp_min(1.0)


class _CrossAttention(nn.Module):
    """Pre-norm cross-attention block of the embedding module: queries [B, Q, d] over context [B, S, d]."""

    def __init__(self, dim: int, num_heads: int):
        super().__init__()
        if dim % num_heads:
            raise ValueError(f"hidden_dim = {dim}: expected a multiple of num_heads = {num_heads}")
        self.num_heads = num_heads
        self.ln_q, self.ln_kv, self.ln2 = nn.LayerNorm(dim), nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.q, self.kv, self.out = nn.Linear(dim, dim), nn.Linear(dim, 2 * dim), nn.Linear(dim, dim)
        self.ff1, self.ff2 = nn.Linear(dim, 2 * dim), nn.Linear(2 * dim, dim)

    def forward(self, q: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        B, S, d = context.shape
        Q, heads = q.size(1), self.num_heads
        qh = self.q(self.ln_q(q)).view(B, Q, heads, d // heads).transpose(1, 2)
        kv = self.kv(self.ln_kv(context)).view(B, S, 2, heads, d // heads).permute(2, 0, 3, 1, 4)
        a = torch.softmax(torch.matmul(qh, kv[0].transpose(-2, -1)) * (1.0 / math.sqrt(d // heads)), -1)
        a = torch.matmul(a, kv[1]).transpose(1, 2).reshape(B, Q, d)
        q = q + self.out(a)
        return q + self.ff2(torch.relu(self.ff1(self.ln2(q))))


class PointTrackHead(nn.Module):
    """ΔP̂ = head(z [B, H, d], points [B, N, D], context [B, S, d] (expert only)) -> [B, H, N, D] in point units.

    hidden_dim: d, the width of z. point_dim: D, 3 for world points, 2 for image tracks. horizon: H (needed for the
    expert's queries). expert: z from the embedding module over `context` instead of the given z. num_heads: the
    embedding module's attention heads. point_input=False: the ablation without P_t — a learned embedding per point
    slot (num_points of them) replaces e_t. pool_horizon: z mean-pooled over the horizon, one output slot (the
    goal-only target). Set `point_mean` / `point_std` (buffers, [D]) to your points' statistics."""

    def __init__(self, hidden_dim: int, point_dim: int = 3, horizon: int = 8, expert: bool = False,
                 num_heads: int = 4, point_input: bool = True, num_points: Optional[int] = None,
                 pool_horizon: bool = False):
        super().__init__()
        d = hidden_dim
        self.hidden_dim, self.point_dim, self.horizon = d, point_dim, horizon
        self.expert, self.point_input, self.pool_horizon = expert, point_input, pool_horizon
        if expert:
            self.expert_queries = nn.Parameter(torch.randn(horizon, d) * 0.02)
            self.embedding = _CrossAttention(d, num_heads)
        if point_input:
            self.pm1, self.pm2 = nn.Linear(point_dim, d), nn.Linear(d, d)
        else:
            if not num_points:
                raise ValueError("point_input=False: expected num_points (one learned embedding per point slot)")
            self.point_queries = nn.Parameter(torch.randn(num_points, d) * 0.02)
        self.f1 = nn.Linear(2 * d, d)  # over [z; e]: applied as its z half plus its e half (no [B, H, N, 2d] tensor)
        self.f2, self.f3 = nn.Linear(d, d), nn.Linear(d, point_dim)
        self.register_buffer("point_mean", torch.zeros(point_dim))
        self.register_buffer("point_std", torch.ones(point_dim))

    def forward(self, z: torch.Tensor, points: torch.Tensor, context: Optional[torch.Tensor] = None) -> torch.Tensor:
        d = self.hidden_dim
        if self.expert:
            if context is None:
                raise ValueError("expert head: expected the policy's context tokens [B, S, d], found None")
            z = self.embedding(self.expert_queries.unsqueeze(0).expand(context.size(0), -1, -1), context)
        if self.pool_horizon:
            z = z.mean(1, keepdim=True)
        if self.point_input:
            e = self.pm2(torch.relu(self.pm1((points - self.point_mean) / self.point_std)))
        else:
            e = self.point_queries.unsqueeze(0).expand(points.size(0), -1, -1)
        w_z, w_e = self.f1.weight[:, :d], self.f1.weight[:, d:]
        h = torch.relu(torch.matmul(z, w_z.t()).unsqueeze(2) + torch.matmul(e, w_e.t()).unsqueeze(1) + self.f1.bias)
        return self.f3(torch.relu(self.f2(h)))

    @classmethod
    def from_checkpoint(cls, path: str) -> "PointTrackHead":
        """The head of a p4d train checkpoint (OUT/checkpoint/model.pt) with its weights and point statistics."""
        saved = torch.jit.load(path, map_location="cpu")
        if not hasattr(saved, "config_json"):
            raise ValueError(f"{path}: config_json: expected a p4d train checkpoint, found none")
        config = json.loads(saved.config_json)
        if not config["point_head"]:
            raise ValueError(f"{path}: config.point_head: expected a policy trained with the head, found false")
        head = cls(config["hidden_dim"], config["point_dim"], config["horizon"], config["expert"],
                   config["num_heads"], config["point_input"], config.get("num_points"),
                   config.get("pool_horizon", False))
        head.load_p4d_state({name: value for name, value in saved.point_head.state_dict().items()})
        return head

    def load_p4d_state(self, state: dict) -> None:
        """Loads the tensors of a p4d point_head module (names pm1_w, fz_w, expert.ln_q_w, ...)."""
        renamed = {}
        for name, value in state.items():
            if name in ("fz_w", "fe_w", "fz_b"):
                continue
            name = name.replace("expert.", "embedding.")
            if name.endswith("_w") and name not in ("expert_queries",):
                name = name[:-2] + ".weight"
            elif name.endswith("_b"):
                name = name[:-2] + ".bias"
            renamed[name] = value
        renamed["f1.weight"] = torch.cat([state["fz_w"], state["fe_w"]], 1)
        renamed["f1.bias"] = state["fz_b"]
        self.load_state_dict(renamed)
