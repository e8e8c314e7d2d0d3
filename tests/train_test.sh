#!/usr/bin/env bash
# End-to-end tests of the training core: p4d windows against the Python reader (python/p4d_tracks), the torch
# Dataset, p4d train (outputs, resume = uninterrupted run, baseline without the head, the exported policy in
# Python), bad input. Usage: tests/train_test.sh PATH/TO/p4d
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$(dirname "$0")/.."
export PYTHONPATH=$PWD/python
pick=samples/tabletop_pick

# ---- the Python reader yields the windows p4d train trains on, bit for bit ----
section python_windows
windows_match() {  # windows_match NAME OPTIONS...: p4d windows vs p4d_tracks.EpisodeWindows with the same options
  local name=$1
  shift
  must "$p4d" windows "$pick" --tracks-file gt_tracks.h5 -o "$tmp/windows.h5" "$@" >/dev/null 2>&1
  check "$name" "$python" - "$tmp/windows.h5" "$pick" "$@" <<'PY'
import sys, h5py, numpy as np, p4d_tracks
path, episode, args = sys.argv[1], sys.argv[2], sys.argv[3:]
o = p4d_tracks.WindowOptions()
i = 0
while i < len(args):
    key = args[i].lstrip("-").replace("-", "_")
    value = args[i + 1]
    if key in ("num_points", "horizon", "seed"): setattr(o, key, int(value))
    else: setattr(o, key, value)
    i += 2
ep = p4d_tracks.EpisodeWindows(episode, episode + "/gt_tracks.h5", o)
with h5py.File(path) as f:
    assert len(ep) == f["frame_index"].shape[0], (len(ep), f["frame_index"].shape)
    assert np.array_equal(f["track_ids"][0], ep.track_ids), "track ids differ"
    for w in range(len(ep)):
        item = ep[int(f["frame_index"][w])]
        for key in ("points", "targets", "target_mask", "actions", "action_mask", "proprio"):
            if not np.array_equal(f[key][w], item[key]):
                sys.exit(f"window {w}: {key} differs (max {np.abs(f[key][w] - item[key]).max()})")
PY
}
windows_match "python windows = p4d windows (defaults, 300 points, seed 5)" --num-points 300 --seed 5
windows_match "python windows = p4d windows (hidden points masked)" --num-points 300 --hidden-points mask
windows_match "python windows = p4d windows (goal target, hidden points, scene points)" --num-points 200 \
  --target goal --hidden-points count --point-set scene --horizon 5
windows_match "python windows = p4d windows (robot points with repeats: N_p above the robot's tracks)" \
  --num-points 2000 --point-set robot --horizon 3

check "torch Dataset: windows with episode and frame, batched by a DataLoader" "$python" - "$pick" <<'PY'
import sys, torch, p4d_tracks
from torch.utils.data import DataLoader
episode = sys.argv[1]
ds = p4d_tracks.TrackWindowDataset([episode], [episode + "/gt_tracks.h5"], p4d_tracks.WindowOptions(num_points=128))
assert len(ds) == 60, len(ds)
item = ds[ds.find(episode, 20)]
assert item["frame_index"] == 20 and item["episode"] == episode
batch = next(iter(DataLoader(ds, batch_size=4, shuffle=False)))
assert batch["targets"].shape == (4, 8, 128, 3), batch["targets"].shape
assert batch["actions"].shape == (4, 8, 6) and batch["proprio"].shape == (4, 6)
assert batch["target_mask"].sum() > 0
background = ds.episodes[0].labels == 1
assert torch.all(batch["targets"][:, :, torch.from_numpy(background)] == 0), "static points moved"
PY

# ---- p4d train: outputs; a resumed run equals an uninterrupted one ----
section train
small=(--tracks-file gt_tracks.h5 --hidden-dim 32 --window-num-points 64 --batch-size 4 --seed 3)
must "$p4d" train "$pick" "${small[@]}" -o "$tmp/straight" --steps 8 --checkpoint-every 100 >/dev/null 2>&1
check "train writes policy.pt, losses.csv (8 steps), losses.png, checkpoint, summary.json" \
  test -f "$tmp/straight/policy.pt" -a -f "$tmp/straight/losses.png" -a -f "$tmp/straight/checkpoint/model.pt" \
  -a -f "$tmp/straight/summary.json" -a "$(wc -l <"$tmp/straight/losses.csv")" -eq 9
must "$p4d" train "$pick" "${small[@]}" -o "$tmp/resumed" --steps 5 --checkpoint-every 2 >/dev/null 2>&1
must "$p4d" train "$pick" "${small[@]}" -o "$tmp/resumed" --steps 8 --checkpoint-every 2 >/dev/null 2>"$tmp/resume.log"
check "a second run resumes from the checkpoint" grep -q "resumed from the checkpoint at step 5" "$tmp/resume.log"
check "5 steps + 3 resumed steps give the uninterrupted run's losses exactly" \
  cmp -s "$tmp/straight/losses.csv" "$tmp/resumed/losses.csv"
must "$p4d" train "$pick" "${small[@]}" -o "$tmp/baseline" --steps 2 --no-point-head >/dev/null 2>&1
check "exported policies: same parameters with and without the head, actions [B, H, A] from images + proprio" \
  "$python" - "$tmp/straight" "$tmp/baseline" <<'PY'
import json, sys, torch
with_head, baseline = (torch.jit.load(d + "/policy.pt") for d in sys.argv[1:3])
count = lambda m: sum(p.numel() for p in m.parameters())
summary = json.load(open(sys.argv[1] + "/summary.json"))["summary"]
assert count(with_head) == count(baseline) == summary["parameters_backbone"], (count(with_head), count(baseline))
assert summary["parameters_head"] > 0
assert json.load(open(sys.argv[2] + "/summary.json"))["summary"]["parameters_head"] == 0
assert not any("point_head" in n for n, _ in with_head.named_parameters())
actions = with_head(torch.zeros(2, 3, 3, 48, 64, dtype=torch.uint8), torch.zeros(2, 6))
assert actions.shape == (2, 8, 6) and torch.isfinite(actions).all(), actions.shape
PY

# ---- validation: held-out episodes, every point loss next to the zero predictor's ----
section validation
if in_section; then
  mkdir -p "$tmp/data"
  for name in a b c d e; do cp -r "$pick" "$tmp/data/$name"; done
fi
must "$p4d" train "$tmp"/data/{a,b,c,d,e} "${small[@]}" -o "$tmp/val" --steps 6 --validation-every 3 \
  --validation-windows 20 >/dev/null 2>&1
check "validation: 1 of 5 episodes held out, losses.csv has validation rows at steps 3 and 6, the zero predictor's \
point loss on every row and in the summary" "$python" - "$tmp/val" "$tmp/data" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1] + "/losses.csv")))
assert list(rows[0]) == ["step", "total", "action", "point", "zero_point", "val_action", "val_point",
                         "val_zero_point"], list(rows[0])
assert [r["step"] for r in rows if r["val_action"]] == ["3", "6"], [r["step"] for r in rows if r["val_action"]]
assert all(float(r["zero_point"]) > 0 for r in rows)
s = json.load(open(sys.argv[1] + "/summary.json"))["summary"]
assert s["num_episodes"] == 4 and len(s["validation_episodes"]) == 1 and s["validation_windows"] == 20, s
assert s["validation_episodes"][0].startswith(sys.argv[2]), s["validation_episodes"]
assert abs(s["validation_point_loss"] - float(rows[-1]["val_point"])) < 1e-6
# The held-out episode is a copy of the others: the zero predictor scores the same on its windows' mean.
assert 0 < s["validation_zero_point_loss"] < 10 * s["last_zero_point_loss"] + 1, s
PY
must "$p4d" train "$pick" "${small[@]}" -o "$tmp/noval" --steps 2 >/dev/null 2>&1
check "validation: none with one episode (the summary says so: no episodes, losses null)" "$python" - "$tmp/noval" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))["summary"]
assert s["validation_episodes"] == [] and s["validation_point_loss"] is None, s
PY
must "$p4d" train "$pick" --tracks-file "$PWD/$pick/gt_tracks.h5" --hidden-dim 32 --window-num-points 16 --steps 1 \
  -o "$tmp/path_tracks" >/dev/null 2>&1
check "--tracks-file takes a path with one episode: one step on its 60 windows of 16 points" \
  "$python" - "$tmp/path_tracks" <<'PY'
import json, os, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
assert os.path.getsize(sys.argv[1] + "/policy.pt") > 0, "no policy"
assert s["summary"]["steps"] == 1 and s["summary"]["num_windows"] == 60 and s["options"]["num_points"] == 16, s
assert s["episodes"] == ["samples/tabletop_pick"], s["episodes"]
PY

# ---- the drop-in PyTorch head equals the libtorch head on the same weights ----
section python_head
for variant in plain expert no_points goal; do
  case $variant in
    plain) extra=() ;;
    expert) extra=(--expert) ;;
    no_points) extra=(--no-point-input) ;;
    goal) extra=(--window-target goal) ;;
  esac
  must "$p4d" train "$pick" "${small[@]}" -o "$tmp/head_$variant" --steps 3 "${extra[@]}" >/dev/null 2>&1
  check "python PointTrackHead = libtorch head ($variant), masked_l1 = the documented loss" \
    "$python" - "$tmp/head_$variant/checkpoint/model.pt" <<'PY'
import sys, torch, p4d_tracks
saved = torch.jit.load(sys.argv[1])
head = p4d_tracks.PointTrackHead.from_checkpoint(sys.argv[1])
torch.manual_seed(0)
d, H, N = head.hidden_dim, head.horizon, 64
z, points, context = torch.randn(3, H, d), torch.randn(3, N, 3) * 0.3, torch.randn(3, 25, d)
with torch.no_grad():
    expected = saved.point_head.forward(points, z, context)
    got = head(z, points, context)
assert got.shape == expected.shape, (got.shape, expected.shape)
assert (got - expected).abs().max() < 1e-5, (got - expected).abs().max()
assert expected.std() > 0
target, mask = torch.randn(3, H, N, 3), (torch.rand(3, H, N) > 0.5).float()
loss = p4d_tracks.masked_l1(got, target, mask)
reference = sum(float((got.expand_as(target)[b, h, n] - target[b, h, n]).abs().sum())
                for b, h, n in mask.nonzero().tolist()) / (3 * mask.sum())
assert abs(float(loss) - float(reference)) < 1e-4, (float(loss), float(reference))
loss.backward() if loss.requires_grad else None
PY
done

# ---- the default run learns more than "nothing moves" (issue 16: >= 20 % below the zero predictor) ----
section defaults
must "$p4d" train "$pick" --tracks-file gt_tracks.h5 -o "$tmp/defaults" >/dev/null 2>&1
check "default p4d train: the final point loss on the training windows >= 20 % below the zero predictor's" \
  "$python" - "$tmp/defaults" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))["summary"]
print(f"point L1 {s['final_train_point_loss']:.4f}, zero predictor {s['final_train_zero_point_loss']:.4f}")
assert s["steps"] == 600 and s["final_train_point_loss"] <= 0.8 * s["final_train_zero_point_loss"], s
PY

# ---- bad input ----
section bad_input
expect_bad_input "train: a checkpoint of another architecture" "config.hidden_dim: expected 64" "" -- \
  train "$pick" --tracks-file gt_tracks.h5 --hidden-dim 64 --window-num-points 64 --batch-size 4 --seed 3 \
  -o "$tmp/straight" --steps 9
expect_bad_input "train: a checkpoint of other window options names the field" "options.window_seed: expected 4" "" \
  -- train "$pick" "${small[@]}" --window-seed 4 -o "$tmp/straight" --steps 9
expect_bad_input "train: an unknown point set" "expected all|robot|scene, found 'robots'" "$tmp/robots" -- \
  train "$pick" "${small[@]}" --window-point-set robots -o "$tmp/robots"
expect_bad_input "train: tracks shorter than the horizon" "at least horizon + 1 = 61 frames, found 60" \
  "$tmp/short" -- train "$pick" --tracks-file gt_tracks.h5 --window-horizon 60 -o "$tmp/short"
expect_bad_input "train: tracks whose frame count differs from the episode" "60 frames (as episode" "$tmp/other" -- \
  train "$pick" --tracks samples/synthetic_tabletop/gt_tracks.h5 -o "$tmp/other"
"$python" - "$pick/gt_tracks.h5" "$tmp/nan.h5" <<'PY'
import shutil, sys, h5py, numpy as np
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    points = f["points"][()]
    points[17, 5, 1] = np.nan
    f["points"][...] = points
PY
expect_bad_input "train: NaN in the tracks names the episode and frame" "episode $pick: $tmp/nan.h5: points: expected finite coordinates, found NaN at frame 17, point 5" \
  "$tmp/nan_out" -- train "$pick" --tracks "$tmp/nan.h5" -o "$tmp/nan_out"
expect_bad_input "train: an episode without actions" "actions.csv: file: expected a per-frame table" "$tmp/noact" -- \
  train samples/synthetic_tabletop --tracks-file gt_tracks.h5 --window-horizon 4 -o "$tmp/noact"
finish
