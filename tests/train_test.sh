#!/usr/bin/env bash
# End-to-end tests of the training core: p4d windows against the Python reader (python/p4d_tracks), the torch
# Dataset, p4d train (outputs, resume = uninterrupted run, baseline without the head, the exported policy in
# Python), bad input. Usage: tests/train_test.sh PATH/TO/p4d
set -uo pipefail
p4d=$(realpath "$1")
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source tests/lib.sh
python=/usr/bin/python3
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
