#!/usr/bin/env bash
# End-to-end tests of `p4d segment` feeding `p4d track` on episodes without external masks (the samples' images
# alone), and the tracker on the held-out scene (rendered here from samples/scenes/held_out_stack.xml). Split from
# simulate_test.sh so that the two run in parallel.
# Usage: tests/segment_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$root"
section samples

# Instances without external masks: the pick episode's images alone (no masks), segmented by p4d segment
# (foreground, table plane, Euclidean clusters, identities over time) and, with the robot's model and joint
# positions, the robot's bodies; then tracked with the ground truth's queries and scored.
for sample in tabletop_pick drawer_open; do
  without_masks samples/$sample "$tmp/auto_$sample" rig.yaml proprio.csv timestamps.txt
  must "$p4d" segment "$tmp/auto_$sample" -o "$tmp/auto_$sample" --robot-model samples/scenes/$sample.xml >/dev/null 2>&1
  must "$p4d" track "$tmp/auto_$sample" --queries samples/$sample/gt_tracks.h5 -o "$tmp/auto_$sample.h5" \
    --robot-model samples/scenes/$sample.xml >/dev/null 2>&1
  for points in all moving; do
    must "$p4d" eval --gt samples/$sample/gt_tracks.h5 --pred "$tmp/auto_$sample.h5" --points $points \
      --summary "$tmp/auto_${sample}_$points.json" >/dev/null 2>&1
  done
done
# The frame cache (default: each depth image decoded once, ahead of the passes) changes nothing: the same masks'
# bytes, masks.yaml and numbers as decoding every image again (--frame-cache-mb 0).
without_masks samples/tabletop_pick "$tmp/uncached_pick" rig.yaml proprio.csv timestamps.txt
must "$p4d" segment "$tmp/uncached_pick" -o "$tmp/uncached_pick" --robot-model samples/scenes/tabletop_pick.xml \
  --frame-cache-mb 0 >/dev/null 2>&1
check "segment with the frame cache (default) = without it (--frame-cache-mb 0): every mask's bytes, masks.yaml" \
  "$python" - "$tmp/auto_tabletop_pick" "$tmp/uncached_pick" <<'PY'
import filecmp, json, os, sys
cached, uncached = sys.argv[1:]
masks = 0
for camera in sorted(os.listdir(uncached)):
    folder = os.path.join(uncached, camera, "mask")
    if not os.path.isdir(folder):
        continue
    names = sorted(os.listdir(folder))
    assert names == sorted(os.listdir(os.path.join(cached, camera, "mask"))), camera
    match, mismatch, errors = filecmp.cmpfiles(folder, os.path.join(cached, camera, "mask"), names, shallow=False)
    assert not mismatch and not errors, (camera, mismatch, errors)
    masks += len(match)
assert masks >= 100, masks
assert filecmp.cmp(f"{cached}/masks.yaml", f"{uncached}/masks.yaml", shallow=False)
a, b = (json.load(open(f"{d}/segment_summary.json")) for d in (cached, uncached))
for key in ("values", "foreground_fraction", "dropped_small_clusters", "dropped_short_instances", "plane"):
    assert a[key] == b[key], key
PY
expect_bad_input "segment --frame-cache-mb -1: one-line error, exit 2, nothing written" "frame_cache_mb" \
  "$tmp/bad_cache" -- segment samples/tabletop_pick -o "$tmp/bad_cache" --frame-cache-mb -1
check "segment --robot-model: robot bodies from the model, objects as instances (pick: cube one rigid instance)" \
  "$python" - "$tmp/auto_tabletop_pick" <<'PY'
import sys, yaml
values = yaml.safe_load(open(sys.argv[1] + "/masks.yaml"))["values"]
robot = [v["body"] for v in values if v["label"] == "robot"]
assert robot == ["robot_base", "column", "carriage", "arm", "wrist", "gripper", "finger_left", "finger_right"], robot
objects = [v for v in values if v["label"] == "object"]
assert len(objects) == 1 and objects[0]["rigid"] and objects[0]["first_frame"] == 0, objects
PY
check "track on p4d segment's masks with the robot model: pick 3D-AJ 85.0 / APD 96.2 / OA 94.7 (moving 78.0), drawer 75.5 / 90.5 / 93.9 (moving 62.7)" \
  "$python" - "$tmp" <<'PY'
import json, sys
want = {("tabletop_pick", "all"): (0.8500, 0.9617, 0.9465), ("tabletop_pick", "moving"): (0.7804, 0.9255, 0.9253),
        ("drawer_open", "all"): (0.7551, 0.9052, 0.9389), ("drawer_open", "moving"): (0.6270, 0.8219, 0.9173)}
for (sample, points), (aj, apd, oa) in want.items():
    m = json.load(open(f"{sys.argv[1]}/auto_{sample}_{points}.json"))["camera_mean"]
    got = (m["average_jaccard"], m["average_pts_within"], m["occlusion_accuracy"])
    assert all(g > w - 0.005 for g, w in zip(got, (aj, apd, oa))), (sample, points, got)
PY

# ---- the held-out scene (samples/scenes/held_out_stack.xml, never used to choose an option) ----
# The arm stacks a can on a block past a box; new objects, textures, lights and cameras. Rendered here, tracked
# with the rendered masks (vision only and with the robot model) and with p4d segment's masks and the robot model.
section held_out
held=samples/scenes/held_out_stack.xml
must "$p4d" simulate script $held samples/scenes/held_out_stack_motion.yaml -o "$tmp/held_states.csv" >/dev/null 2>&1
must "$p4d" simulate render $held "$tmp/held_states.csv" -o "$tmp/held" --image-format jpg --jpeg-quality 90 \
  --robot-root-body robot_base >/dev/null 2>&1
must "$p4d" simulate tracks $held "$tmp/held_states.csv" -o "$tmp/held_gt.h5" --robot-root-body robot_base \
  --cube-center-m -0.1 0 0.25 --cube-side-m 1.2 >/dev/null 2>&1
without_masks "$tmp/held" "$tmp/held_auto" rig.yaml proprio.csv timestamps.txt
must "$p4d" segment "$tmp/held_auto" -o "$tmp/held_auto" --robot-model $held >/dev/null 2>&1
for run in vision robot auto; do
  episode="$tmp/held"; model=(--robot-model $held)
  if [ $run = vision ]; then model=(); fi
  if [ $run = auto ]; then episode="$tmp/held_auto"; fi
  must "$p4d" track "$episode" --queries "$tmp/held_gt.h5" -o "$tmp/held_$run.h5" "${model[@]}" >/dev/null 2>&1
  for points in all moving; do
    must "$p4d" eval --gt "$tmp/held_gt.h5" --rig "$tmp/held/rig.yaml" --pred "$tmp/held_$run.h5" --points $points \
      --summary "$tmp/held_${run}_$points.json" >/dev/null 2>&1
  done
done
for baseline in static flow; do
  must "$p4d" eval --gt "$tmp/held_gt.h5" --rig "$tmp/held/rig.yaml" --baseline $baseline --episode "$tmp/held" \
    --summary "$tmp/held_$baseline.json" >/dev/null 2>&1
done
check "held-out scene: 3D-AJ / APD / OA vision 77.9 / 91.8 / 94.5, robot model 87.7 / 96.8 / 95.8 (moving 74.5), p4d segment + robot model 85.7 / 95.9 / 95.1 (moving 74.7); baselines beaten" \
  "$python" - "$tmp" <<'PY'
import json, sys
d = sys.argv[1]
want = {("vision", "all"): (0.7786, 0.9175, 0.9446), ("robot", "all"): (0.8765, 0.9677, 0.9577),
        ("robot", "moving"): (0.7452, 0.8824, 0.9259), ("auto", "all"): (0.8571, 0.9592, 0.9510),
        ("auto", "moving"): (0.7471, 0.8697, 0.9233)}
keys = ("average_jaccard", "average_pts_within", "occlusion_accuracy")
for (run, points), expected in want.items():
    m = json.load(open(f"{d}/held_{run}_{points}.json"))["camera_mean"]
    assert all(m[k] > w - 0.005 for k, w in zip(keys, expected)), (run, points, [m[k] for k in keys])
ours = json.load(open(f"{d}/held_vision_all.json"))["camera_mean"]
for baseline in ("static", "flow"):
    b = json.load(open(f"{d}/held_{baseline}.json"))["camera_mean"]
    assert all(ours[k] > b[k] for k in keys), (baseline, b)
PY

# ---- p4d bench segment: segmentation against tracking per camera-frame, CPU and wall time, on a small episode ----
section bench
must "$p4d" bench segment --scene samples/synthetic_tabletop --repetitions 1 --json "$tmp/bench_segment.json" \
  >"$tmp/bench_segment.out" 2>&1
check "bench segment: CPU and wall times of segmenting and tracking, per camera-frame, and their ratios" \
  "$python" - "$tmp/bench_segment.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))
assert b["benchmark"] == "segment" and b["episode"] == "samples/synthetic_tabletop", b
for key in ("segment_s", "track_s", "segment_cpu_s", "track_cpu_s"):
    assert 0 < b[key] < 60, (key, b[key])
assert abs(b["ratio"] - b["segment_cpu_s"] / b["track_cpu_s"]) < 1e-9, b
assert abs(b["wall_ratio"] - b["segment_s"] / b["track_s"]) < 1e-9, b
# Per camera-frame: the synthetic episode has 2 cameras x 12 frames.
assert abs(b["segment_ms_per_camera_frame"] - 1000 * b["segment_cpu_s"] / 24) < 1e-6, b
assert 0.05 < b["ratio"] < 20, b["ratio"]
PY

finish
