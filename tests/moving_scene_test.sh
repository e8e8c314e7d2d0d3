#!/usr/bin/env bash
# The moving-scene benchmark (`p4d gt moving-scene`, docs/benchmarks.md "Where the scene moves"): the real Kinect
# sequence of ../shared/data with its camera declared fixed, so that the static scene moves through the images as the
# hand-held camera moved; the tracker, with and without --follow-motion, against the naive flow baseline of the same
# run. Skipped without ../shared/data. Usage: tests/moving_scene_test.sh PATH_TO_P4D
set -uo pipefail
p4d=$1
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$root/tests/lib.sh"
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
  must "$p4d" track "$moving" --queries "$moving/gt.h5" --follow-motion -o "$tmp/follow.h5" >/dev/null 2>&1
  must "$p4d" eval --gt "$moving/gt.h5" --pred "$tmp/follow.h5" --summary "$tmp/follow.json" >/dev/null 2>&1
  must "$p4d" eval --gt "$moving/gt.h5" --baseline flow --summary "$tmp/flow.json" >/dev/null 2>&1
  check "moving scene, 50 frames: naive flow 3D-AJ 29.4 / OA 77.0; p4d track 6.7 / 40.1 (holds still); --follow-motion 29.3 / 69.9" \
    /usr/bin/python3 -c "
import json, sys
m = [json.load(open(p))['camera_mean'] for p in sys.argv[1:]]
expected = [(0.0669, 0.4010), (0.2926, 0.6988), (0.2941, 0.7700)]
for got, (aj, oa) in zip(m, expected):
    assert abs(got['average_jaccard'] - aj) < 0.005 and abs(got['occlusion_accuracy'] - oa) < 0.005, (got, aj, oa)
" "$tmp/default.json" "$tmp/follow.json" "$tmp/flow.json"
  check "track --follow-motion: the depth noise is the Kinect's quantisation (0.86 mm x z^2), not the collapsed 5e-9 m" \
    /usr/bin/python3 -c "
import json, sys
s = json.load(open(sys.argv[1]))
assert abs(s['depth_noise_at_1m_m'] - 0.00086) < 0.00005, s['depth_noise_at_1m_m']
" "$tmp/follow.summary.json"
else
  skip "the tracker on the moving scene" "$tum is absent"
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
