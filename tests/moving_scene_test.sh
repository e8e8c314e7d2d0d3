#!/usr/bin/env bash
# The moving-scene benchmark (`p4d gt moving-scene`, docs/benchmarks.md "Where the scene moves"): the real Kinect
# sequence of ../shared/data with its camera declared fixed, so that the static scene moves through the images as the
# hand-held camera moved; the tracker (which follows the image where there are no masks) and the tracker holding
# points still (--follow-motion off) against the naive flow baseline of the same run; the whole part; a later window.
# Skipped without ../shared/data. Usage: tests/moving_scene_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
tum=../shared/data/tum_fr3_teddy_part
moving="$tmp/moving50"

# ---- the construction: 50 frames, the camera fixed, the ground truth in its frame ----
section build
if [ -d "$tum" ]; then
  must "$p4d" gt moving-scene "$tum" --frames 50 -o "$moving" >/dev/null 2>&1
  must "$p4d" info "$moving" --json "$tmp/moving_info.json" >/dev/null 2>&1
  check "gt moving-scene: a TUM episode of 50 frames, every pose the identity, fr3 intrinsics kept" \
    /usr/bin/python3 -c "
import json, sys
i = json.load(open(sys.argv[1]))
assert i['frames'] == 50, i['frames']
assert i['intrinsics_source'] == 'intrinsics.yaml', i['intrinsics_source']
rows = [l.split() for l in open(sys.argv[2]) if not l.startswith('#')]
assert len(rows) == 50 and all(r[1:] == ['0', '0', '0', '0', '0', '0', '1'] for r in rows), rows[:2]
import re
k = [float(x) for x in re.findall(r'[-0-9.e+]+', open(sys.argv[3]).read().split('camera_matrix')[1].split(']')[0].split('[')[1])]
assert abs(k[0] - 535.4) < 1e-9 and abs(k[4] - 539.2) < 1e-9 and abs(k[2] - 320.1) < 1e-9 and abs(k[5] - 247.6) < 1e-9, k
" "$tmp/moving_info.json" "$moving/groundtruth.txt" "$moving/intrinsics.yaml"
  check "gt moving-scene: 256 object points that move rigidly (pairwise distances kept), 10.5 mm at frame 1, 209 mm at 49 (medians); visible 66.3 %" \
    /usr/bin/python3 -c "
import h5py, json, sys
import numpy as np
f = h5py.File(sys.argv[1], 'r')
p = f['points'][:]
assert p.shape == (50, 256, 3), p.shape
assert (f['label'][:] == 3).all(), 'labels are object'
d0 = np.linalg.norm(p[0][:, None] - p[0][None], axis=-1)
for t in (1, 25, 49):
    dt = np.linalg.norm(p[t][:, None] - p[t][None], axis=-1)
    assert np.abs(dt - d0).max() < 1e-5, (t, np.abs(dt - d0).max())
moved = [np.median(np.linalg.norm(p[t] - p[0], axis=-1)) for t in (1, 49)]
assert abs(moved[0] - 0.0105) < 0.0005 and abs(moved[1] - 0.209) < 0.005, moved
s = json.load(open(sys.argv[2]))
assert abs(s['visible_fraction'] - 0.663) < 0.002, s['visible_fraction']
" "$moving/gt.h5" "$moving/gt.summary.json"
else
  skip "gt moving-scene on the real fr3 sequence" "$tum is absent"
fi

# ---- the tracker against the naive baseline, measured in the same run ----
section track
if [ -d "$tum" ]; then
  must "$p4d" track "$moving" --queries "$moving/gt.h5" -o "$tmp/default.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$moving/gt.h5" --pred "$tmp/default.h5" --summary "$tmp/default.json" >/dev/null 2>&1
  must "$p4d" track "$moving" --queries "$moving/gt.h5" --follow-motion off -o "$tmp/still.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$moving/gt.h5" --pred "$tmp/still.h5" --summary "$tmp/still.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$moving/gt.h5" --baseline flow --summary "$tmp/flow.json" >/dev/null 2>&1
  check "moving scene, 50 frames: p4d track (follows: no masks) 3D-AJ 61.9 / OA 89.9; naive flow 29.4 / 77.0; --follow-motion off 6.7 / 40.1 (holds still)" \
    /usr/bin/python3 -c "
import json, sys
m = [json.load(open(p))['camera_mean'] for p in sys.argv[1:]]
expected = [(0.6193, 0.8985), (0.2941, 0.7700), (0.0669, 0.4010)]
for got, (aj, oa) in zip(m, expected):
    assert abs(got['average_jaccard'] - aj) < 0.005 and abs(got['occlusion_accuracy'] - oa) < 0.005, (got, aj, oa)
" "$tmp/default.json" "$tmp/flow.json" "$tmp/still.json"
  check "moving scene: the goals of issue 24 — 3D-AJ >= 60 and >= naive + 25, OA >= 88" \
    /usr/bin/python3 -c "
import json, sys
ours, naive = [json.load(open(p))['camera_mean'] for p in sys.argv[1:]]
assert ours['average_jaccard'] >= 0.60 and ours['average_jaccard'] >= naive['average_jaccard'] + 0.25, (ours, naive)
assert ours['occlusion_accuracy'] >= 0.88, ours
" "$tmp/default.json" "$tmp/flow.json"
  check "track: points followed by flow and depth where textured, by their neighbours elsewhere; the depth noise is the Kinect's quantisation (0.86 mm x z^2), not the collapsed 5e-9 m" \
    /usr/bin/python3 -c "
import json, sys
s = json.load(open(sys.argv[1]))
assert abs(s['depth_noise_at_1m_m'] - 0.00086) < 0.00005, s['depth_noise_at_1m_m']
assert 2700 < s['followed_observed'] < 3100 and 8700 < s['followed_by_neighbours'] < 9300, s
assert s['unseen_held'] == 0, s['unseen_held']
" "$tmp/default.summary.json"
else
  skip "the tracker on the moving scene" "$tum is absent"
fi

# ---- the whole shared part (123 frames): drift per 30 frames ----
section whole
if [ -d "$tum" ]; then
  must "$p4d" gt moving-scene "$tum" -o "$tmp/whole" >/dev/null 2>&1
  must "$p4d" track "$tmp/whole" --queries "$tmp/whole/gt.h5" -o "$tmp/whole.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/whole/gt.h5" --pred "$tmp/whole.h5" --summary "$tmp/whole.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/whole/gt.h5" --baseline flow --summary "$tmp/whole_flow.json" >/dev/null 2>&1
  check "moving scene, 123 frames: 3D-AJ 51.0 / OA 90.9 against naive flow 21.9 / 77.9; drift 4 / 8 / 14 / 17 mm at frames 30 / 60 / 90 / 120" \
    /usr/bin/python3 -c "
import json, sys, h5py
import numpy as np
ours, naive = [json.load(open(p))['camera_mean'] for p in sys.argv[1:3]]
assert abs(ours['average_jaccard'] - 0.5101) < 0.005 and abs(ours['occlusion_accuracy'] - 0.9085) < 0.005, ours
assert abs(naive['average_jaccard'] - 0.2190) < 0.005 and abs(naive['occlusion_accuracy'] - 0.7789) < 0.005, naive
g = h5py.File(sys.argv[3], 'r')
gt, visible = g['points'][:], g['visible'][:].astype(bool)
error = np.linalg.norm(h5py.File(sys.argv[4], 'r')['points'][:] - gt, axis=-1)
drift = [np.median(error[t][visible[t]]) for t in (30, 60, 90, 120)]
assert all(abs(d - e) < 0.002 for d, e in zip(drift, (0.0036, 0.0082, 0.0143, 0.0165))), drift
" "$tmp/whole.json" "$tmp/whole_flow.json" "$tmp/whole/gt.h5" "$tmp/whole.h5"
else
  skip "the tracker on the whole moving scene" "$tum is absent"
fi

# ---- another window of the same footage (frames 60-109): the gain is not one excerpt's ----
section window
if [ -d "$tum" ]; then
  mkdir -p "$tmp/later"
  ln -s "$(cd "$tum" && pwd)/rgb" "$tmp/later/rgb"
  ln -s "$(cd "$tum" && pwd)/depth" "$tmp/later/depth"
  cp "$tum/groundtruth.txt" "$tmp/later/"
  for list in rgb depth; do
    (grep '^#' "$tum/$list.txt"; grep -v '^#' "$tum/$list.txt" | tail -n +61) >"$tmp/later/$list.txt"
  done
  must "$p4d" gt moving-scene "$tmp/later" --frames 50 -o "$tmp/later50" >/dev/null 2>&1
  must "$p4d" track "$tmp/later50" --queries "$tmp/later50/gt.h5" -o "$tmp/later.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/later50/gt.h5" --pred "$tmp/later.h5" --summary "$tmp/later.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$tmp/later50/gt.h5" --baseline flow --summary "$tmp/later_flow.json" >/dev/null 2>&1
  check "moving scene, frames 60-109: 3D-AJ 43.0 / OA 86.9 against naive flow 26.7 / 77.1" \
    /usr/bin/python3 -c "
import json, sys
ours, naive = [json.load(open(p))['camera_mean'] for p in sys.argv[1:]]
assert abs(ours['average_jaccard'] - 0.4303) < 0.005 and abs(ours['occlusion_accuracy'] - 0.8693) < 0.005, ours
assert abs(naive['average_jaccard'] - 0.2666) < 0.005 and abs(naive['occlusion_accuracy'] - 0.7709) < 0.005, naive
" "$tmp/later.json" "$tmp/later_flow.json"
else
  skip "the tracker on a later window of the moving scene" "$tum is absent"
fi

# ---- bad input: one line, exit 2, nothing written ----
section bad_input
if [ -d "$tum" ]; then
  "$p4d" gt moving-scene "$root/samples/tabletop_pick" -o "$tmp/not_tum" >"$tmp/not_tum.out" 2>&1
  rc=$?
  check "gt moving-scene of a P4D-layout episode: exit 2, one line naming it and the layout, nothing written" \
    test "$rc" = 2 -a "$(wc -l <"$tmp/not_tum.out")" = 1 -a ! -e "$tmp/not_tum" -a ! -e "$tmp/not_tum.tmp"
  check "... the line names the episode and what was expected" grep -q "tabletop_pick.*TUM-layout" "$tmp/not_tum.out"
  "$p4d" gt moving-scene "$tum" --frames 1 -o "$tmp/one" >"$tmp/one.out" 2>&1
  rc=$?
  check "gt moving-scene --frames 1: exit 2, one line, nothing written" \
    test "$rc" = 2 -a "$(wc -l <"$tmp/one.out")" = 1 -a ! -e "$tmp/one" -a ! -e "$tmp/one.tmp"
else
  skip "bad input of gt moving-scene" "$tum is absent"
fi

finish
