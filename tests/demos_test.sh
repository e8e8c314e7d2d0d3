#!/usr/bin/env bash
# End-to-end tests of the task tools (issue 16): p4d simulate demos (randomised scripted demonstrations as training
# episodes, resumable, extendable), p4d rollout (closed-loop evaluation of an exported policy), bad task files and
# policies. Usage: tests/demos_test.sh PATH/TO/p4d
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$(dirname "$0")/.."
scenes=samples/scenes
small=(--width 64 --height 48 --num-points 128)

# ---- demonstrations ----
section demos
must "$p4d" simulate demos "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" --count 2 "${small[@]}" \
  -o "$tmp/pick" >/dev/null 2>&1
check "pick demos: 2 episodes that pass the task's test, in an index p4d train reads, with exact ground truth, \
from different initial states" "$python" - "$tmp/pick" <<'PY'
import json, os, sys, h5py, numpy as np
out = sys.argv[1]
demos = json.load(open(out + "/demos.json"))
assert demos["succeeded"] == 2 and all(d["success"] and d["ik_error_m"] < 1e-6 for d in demos["demos"]), demos
index = json.load(open(out + "/index.json"))
assert [e["key"] for e in index["entries"]] == ["demo_0000", "demo_0001"], index
for e in index["entries"]:
    for name in ("rig.yaml", "actions.csv", "proprio.csv", "states.csv", "masks.yaml"):
        assert os.path.exists(os.path.join(e["episode"], name)), (e, name)
    with h5py.File(os.path.join(out, e["tracks"])) as f:
        assert f.attrs["hidden_positions"] in (b"exact", "exact") and f["points"].shape == (60, 128, 3)
first = [np.loadtxt(f"{out}/demo_000{i}/states.csv", delimiter=",", max_rows=1) for i in (0, 1)]
assert np.abs(first[0] - first[1]).max() > 0.005, "the two demos start from the same state"
PY
in_section && cp "$tmp/pick/demo_0001/actions.csv" "$tmp/actions_before.csv"
must "$p4d" simulate demos "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" --count 3 "${small[@]}" \
  -o "$tmp/pick" >/dev/null 2>"$tmp/extend.log"
check "a rerun with --count 3 keeps the 2 demos and adds one (seeded per demo)" \
  bash -c 'grep -q "(2 kept from an earlier run)" "$1" && cmp -s "$2/demo_0001/actions.csv" "$3" && test -f "$2/demo_0002/gt_tracks.h5"' \
  _ "$tmp/extend.log" "$tmp/pick" "$tmp/actions_before.csv"
must "$p4d" simulate demos "$scenes/drawer_open.xml" "$scenes/drawer_open_task.yaml" --count 1 "${small[@]}" \
  --cube-center-m -0.05 0 0.25 -o "$tmp/drawer" >/dev/null 2>&1
check "drawer demo: opened by the grasp rule (passes the task's test)" \
  grep -q '"succeeded": 1' "$tmp/drawer/demos.json"

# ---- rollouts ----
section rollout
must "$p4d" simulate demos "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" --count 2 "${small[@]}" \
  -o "$tmp/pick" >/dev/null 2>&1
must "$p4d" train "$tmp/pick/index.json" --hidden-dim 32 --window-num-points 32 --steps 4 -o "$tmp/policy" \
  >/dev/null 2>&1
for run in a b; do
  must "$p4d" rollout "$tmp/policy/policy.pt" "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" \
    --episodes 3 --video-episodes 1 --width 64 --height 48 -o "$tmp/rollout_$run" >/dev/null 2>&1
done
check "rollout: 3 episodes with results, a success rate inside its 95 % interval, a video; the same twice" \
  "$python" - "$tmp/rollout_a" "$tmp/rollout_b" <<'PY'
import json, os, sys
a, b = (json.load(open(d + "/rollouts.json")) for d in sys.argv[1:3])
assert a["episodes_run"] == 3 and len(a["episodes"]) == 3, a
lo, hi = a["success_rate_ci95"]
assert 0 <= lo <= a["success_rate"] <= hi <= 1 and hi - lo > 0.3, a
assert all(e["frames"] > 1 for e in a["episodes"]) and len({e["seed"] for e in a["episodes"]}) == 3
video = os.path.join(sys.argv[1], a["video"])
assert a["video"].startswith("rollouts.") and os.path.getsize(video) > 1000, a["video"]
strip = lambda r: [{k: v for k, v in e.items()} for e in r["episodes"]]
assert strip(a) == strip(b), "two rollouts with the same seed differ"
PY

# ---- the with/without-head experiment script, at toy size ----
section head_experiment
experiment() {  # experiment LOG: the drawer only, 3 demos, 3 steps, 1 rollout episode, seed 0; the table to LOG
  TASKS=drawer_open MATCHED=2 OMEGA=0.5 DEMO_FLAGS="${small[*]}" P4D="$p4d" P4D_THREADS=1 \
    scripts/head_experiment.sh "$tmp/exp" 3 3 1 0 >"$1" 2>/dev/null
}
must experiment "$tmp/exp.table"
check "head_experiment.sh: head / baseline / 2x-steps baseline / head at ω_pt 0.5, one rollout each, the point loss \
next to the zero predictor's, the 2x baseline trained twice the steps" "$python" - "$tmp/exp" <<'PY'
import json, sys
out = sys.argv[1]
rows = [line.split("|")[1:-1] for line in open(out + ".table") if line.startswith("| drawer_open")]
names = ["with the point head", "without (baseline)", "without, 2x the steps", "with the head, ω_pt = 0.5"]
assert [(r[0].strip(), r[1].strip()) for r in rows] == [("drawer_open", name) for name in names], rows
for r in rows:
    assert r[4].strip().endswith("/ 1"), r
    point = r[6].strip()
    assert (point == "-") == ("without" in r[1]), r
    if point != "-":
        assert all(float(x) > 0 for x in point.split("/")), r
    assert float(r[7]) > 0, r
options = {v: json.load(open(f"{out}/drawer_open/{v}-0/summary.json"))["options"] for v in ("head", "long", "omega05")}
assert {v: o["steps"] for v, o in options.items()} == {"head": 3, "long": 6, "omega05": 3}, options
assert options["omega05"]["point_loss_weight"] == 0.5 and options["head"]["point_loss_weight"] == 1, options
assert len(json.load(open(f"{out}/drawer_open/demos/index.json"))["entries"]) == 3
PY
in_section && cp "$tmp/exp/drawer_open/long-0/summary.json" "$tmp/long.json"
must experiment "$tmp/exp.table2"
check "a rerun keeps every finished run (the last training's summary untouched) and prints the same table" \
  bash -c 'cmp -s "$1" "$2" && cmp -s "$3" "$4"' _ "$tmp/exp.table" "$tmp/exp.table2" \
  "$tmp/exp/drawer_open/long-0/summary.json" "$tmp/long.json"

# ---- bad input ----
section bad_input
if in_section; then
  cp "$scenes/tabletop_pick_motion.yaml" "$tmp/"
  sed 's/body: cube, x_m/body: cubes, x_m/' "$scenes/tabletop_pick_task.yaml" >"$tmp/wrong_body.yaml"
  sed 's/^follow:/folow:/' "$scenes/tabletop_pick_task.yaml" >"$tmp/misspelt.yaml"
  sed 's/keyframes: \[5, 6, 7, 8\]/keyframes: [5, 6, 7, 9]/' "$scenes/tabletop_pick_task.yaml" >"$tmp/keyframe.yaml"
  sed 's/y_m: \[-0.05, 0.05\]}/y_m: [-0.05, 0.05], yaw_rad: [0, 0.3]}/' "$scenes/tabletop_pick_task.yaml" >"$tmp/yaw.yaml"
fi
expect_bad_input "demos: a task naming a body the scene lacks" "randomise[0].body: expected a body of" "$tmp/out1" -- \
  simulate demos "$scenes/tabletop_pick.xml" "$tmp/wrong_body.yaml" --count 1 -o "$tmp/out1"
expect_bad_input "demos: a misspelt task key names the closest" "folow: expected a key of this format (closest: follow)" \
  "$tmp/out2" -- simulate demos "$scenes/tabletop_pick.xml" "$tmp/misspelt.yaml" --count 1 -o "$tmp/out2"
expect_bad_input "demos: a follow keyframe past the motion's" "follow[1].keyframes[3]: expected an index into the motion's 9 keyframes after the first" \
  "$tmp/out3" -- simulate demos "$scenes/tabletop_pick.xml" "$tmp/keyframe.yaml" --count 1 -o "$tmp/out3"
expect_bad_input "demos: a yaw range on a body the keyframes follow" "randomise yaw_rad of 'cube': expected no turn" \
  "$tmp/out3y" -- simulate demos "$scenes/tabletop_pick.xml" "$tmp/yaw.yaml" --count 1 -o "$tmp/out3y"
if in_section; then
  "$p4d" simulate demos "$scenes/drawer_open.xml" "$scenes/drawer_open_task.yaml" --count 1 "${small[@]}" \
    -o "$tmp/drawer" >/dev/null 2>&1
  "$p4d" train "$tmp/drawer/index.json" --hidden-dim 32 --window-num-points 16 --steps 1 -o "$tmp/drawer_policy" \
    >/dev/null 2>&1
fi
expect_bad_input "rollout: a policy of other cameras names the camera" "cameras: expected cameras of" "$tmp/out4" -- \
  rollout "$tmp/drawer_policy/policy.pt" "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" -o "$tmp/out4"
expect_bad_input "rollout: a file that is no policy" "expected a P4D policy" "$tmp/out5" -- \
  rollout "$scenes/tabletop_pick_task.yaml" "$scenes/tabletop_pick.xml" "$scenes/tabletop_pick_task.yaml" -o "$tmp/out5"
finish
