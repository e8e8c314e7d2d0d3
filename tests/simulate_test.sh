#!/usr/bin/env bash
# End-to-end tests of `p4d simulate` and `p4d target` on the bundled MuJoCo samples: byte-identical regeneration,
# ground-truth properties the scenes are built for, robomimic HDF5 input with asset re-rooting, bad input.
# Usage: tests/simulate_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$root"
export PYTHONPATH=$PWD/python  # tracks files are read with python/p4d_tracks, the project's one Python reader

# ---- the samples regenerate byte-identically (the same commands as samples/regenerate.sh) ----
section regenerate
scene=samples/scenes/tabletop_pick.xml
must "$p4d" simulate script "$scene" samples/scenes/tabletop_pick_motion.yaml -o "$tmp/states.csv" 2>/dev/null
check "script regenerates the pick states exactly" cmp -s "$tmp/states.csv" samples/tabletop_pick/states.csv
must "$p4d" simulate render "$scene" "$tmp/states.csv" -o "$tmp/pick" --image-format jpg --jpeg-quality 90 \
  --png-compression 9 --robot-root-body robot_base --summary "$tmp/render.json" >/dev/null 2>&1
check "render regenerates the pick episode byte-identically" \
  diff -r -x states.csv -x 'gt_tracks*' samples/tabletop_pick "$tmp/pick"
must "$p4d" simulate tracks "$scene" "$tmp/states.csv" -o "$tmp/gt.h5" --robot-root-body robot_base \
  --cube-center-m -0.1 0 0.25 --cube-side-m 1.2 >/dev/null 2>&1
check "tracks regenerates the pick ground truth" \
  "$python" tests/check_sim_sample.py compare samples/tabletop_pick/gt_tracks.h5 "$tmp/gt.h5"

# ---- what the scenes are built for ----
section scenes
check "pick: cube carried 0.35-0.5 m and hidden behind the crate from the front camera only" \
  "$python" tests/check_sim_sample.py samples/tabletop_pick tabletop_pick
check "drawer: the drawer and its ball slide 0.15 m" "$python" tests/check_sim_sample.py samples/drawer_open drawer_open
check "board: every camera sees the moving board" \
  "$python" tests/check_sim_sample.py samples/apriltag_board apriltag_board
must "$p4d" info samples/apriltag_board >"$tmp/info" 2>&1
check "rendered episodes open as episodes" grep -q "cameras  3" "$tmp/info"
must "$p4d" target samples/scenes/apriltag_board.yaml -o "$tmp/board.png" --png-compression 9 2>/dev/null
check "target redraws the board texture exactly" cmp -s "$tmp/board.png" samples/scenes/apriltag_board.png

# ---- robomimic HDF5: model_file attribute naming assets of another machine, states [time, qpos, qvel] ----
section robomimic
"$python" - "$tmp/demo.hdf5" <<'PY'
import sys, h5py, numpy as np
xml = open("samples/scenes/tabletop_pick.xml").read().replace('file="robot_', 'file="/home/someone/assets/robot_')
states = np.loadtxt("samples/tabletop_pick/states.csv", delimiter=",")
with h5py.File(sys.argv[1], "w") as f:
    demo = f.create_group("data/demo_2")
    demo.attrs["model_file"] = xml
    demo.create_dataset("states", data=states)
PY
expect_bad_input "robomimic model with assets elsewhere names the roots searched" "asset files not found" \
  "$tmp/robomimic.h5" -- simulate tracks "$tmp/demo.hdf5" "$tmp/demo.hdf5" --demo 2 -o "$tmp/robomimic.h5"
must "$p4d" simulate tracks "$tmp/demo.hdf5" "$tmp/demo.hdf5" --demo 2 --asset-roots samples/scenes \
  --robot-root-body robot_base --cube-center-m -0.1 0 0.25 --cube-side-m 1.2 -o "$tmp/robomimic.h5" >/dev/null 2>&1
check "robomimic demo with --asset-root gives the same tracks" \
  "$python" tests/check_sim_sample.py compare samples/tabletop_pick/gt_tracks.h5 "$tmp/robomimic.h5"
# robomimic actions become the rendered episode's actions.csv (frames 0..4 of the demo); proprio = robot joints.
"$python" - "$tmp/demo.hdf5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    T = f["data/demo_2/states"].shape[0]
    f["data/demo_2/actions"] = np.arange(T * 7, dtype=np.float64).reshape(T, 7) / 8.0
PY
must "$p4d" simulate render "$tmp/demo.hdf5" "$tmp/demo.hdf5" --demo 2 --asset-roots samples/scenes --max-frames 5 \
  --robot-root-body robot_base --cameras front -o "$tmp/robomimic_episode" >/dev/null 2>&1
check "render from a robomimic demo writes its actions as actions.csv and the robot joints as proprio.csv" \
  "$python" - "$tmp/robomimic_episode" samples/tabletop_pick <<'PY'
import sys, numpy as np
episode, sample = sys.argv[1:3]
actions = np.loadtxt(episode + "/actions.csv", delimiter=",")
assert actions.shape == (5, 8), actions.shape
assert np.array_equal(actions[:, 0], np.arange(5)) and np.array_equal(actions[:, 1:], np.arange(35).reshape(5, 7) / 8.0)
proprio = np.loadtxt(episode + "/proprio.csv", delimiter=",")
assert np.array_equal(proprio, np.loadtxt(sample + "/proprio.csv", delimiter=",")[:5])
PY

# ---- p4d eval: TAPVid-3D metrics on the ground truth ----
section eval
must "$p4d" eval --gt samples/tabletop_pick/gt_tracks.h5 --pred samples/tabletop_pick/gt_tracks.h5 --summary "$tmp/self.json" \
  >/dev/null 2>&1
must "$p4d" eval --gt samples/tabletop_pick/gt_tracks.h5 --baseline static --summary "$tmp/static.json" >/dev/null 2>&1
check "eval: the ground truth scores 100 against itself; the frozen baseline 29.8 3D-AJ, 82.7 APD, 38.3 OA" \
  "$python" - "$tmp/self.json" "$tmp/static.json" <<'PY'
import json, sys
self_, static = (json.load(open(p)) for p in sys.argv[1:3])
for key in ("average_jaccard", "average_pts_within", "occlusion_accuracy"):
    assert self_["camera_mean"][key] == 1.0 and self_["world"][key] == 1.0, key
m = static["camera_mean"]
assert abs(m["average_jaccard"] - 0.2976) < 5e-4, m["average_jaccard"]
assert abs(m["average_pts_within"] - 0.8269) < 5e-4, m["average_pts_within"]
assert abs(m["occlusion_accuracy"] - 0.3831) < 5e-4, m["occlusion_accuracy"]
assert set(static["cameras"]) == {"front", "left", "right"}
PY
expect_bad_input "eval: prediction of other points" "drawer_open/gt_tracks.h5: shape: expected the ground truth's 60 frames x 1024 points" \
  "$tmp/e.json" -- eval --gt samples/tabletop_pick/gt_tracks.h5 --pred samples/drawer_open/gt_tracks.h5 --summary "$tmp/e.json"
expect_bad_input "eval: neither --pred nor --baseline" "expected exactly one of them, found neither" "$tmp/e.json" -- \
  eval --gt samples/tabletop_pick/gt_tracks.h5 --summary "$tmp/e.json"

# ---- p4d track scored with p4d eval on the ground truth's own query points ----
section track
for name in tabletop_pick drawer_open; do
  must "$p4d" track samples/$name --queries samples/$name/gt_tracks.h5 -o "$tmp/$name.track.h5" >/dev/null 2>&1
  must "$p4d" eval --gt samples/$name/gt_tracks.h5 --pred "$tmp/$name.track.h5" --summary "$tmp/$name.track.json" >/dev/null 2>&1
done
check "track: 3D-AJ 82.4 / APD 93.6 / OA 95.2 on the pick sample, 67.1 / 84.1 / 95.4 on the drawer, background still" \
  "$python" - "$tmp" <<'PY'
import json, sys
expected = {"tabletop_pick": (0.8242, 0.9362, 0.9516), "drawer_open": (0.6707, 0.8411, 0.9535)}
for name, (aj, apd, oa) in expected.items():
    m = json.load(open(f"{sys.argv[1]}/{name}.track.json"))["camera_mean"]
    assert abs(m["average_jaccard"] - aj) < 0.005, (name, m["average_jaccard"])
    assert abs(m["average_pts_within"] - apd) < 0.005, (name, m["average_pts_within"])
    assert abs(m["occlusion_accuracy"] - oa) < 0.005, (name, m["occlusion_accuracy"])
    summary = json.load(open(f"{sys.argv[1]}/{name}.track.summary.json"))
    assert summary["background_drift_m"] == 0.0, summary["background_drift_m"]
    assert summary["depth_noise_at_1m_m"] < 1e-4, summary["depth_noise_at_1m_m"]  # clean renders
    assert summary["parts"] >= 8 and summary["part_fits_rigid"] > 300, summary
PY
# Robot parts posed by forward kinematics (--robot-model): the scene's MJCF, the episode's proprio.csv (joint
# positions, columns named in its header comment) and masks.yaml's bodies; objects are still tracked.
for name in tabletop_pick drawer_open; do
  must "$p4d" track samples/$name --queries samples/$name/gt_tracks.h5 --robot-model samples/scenes/$name.xml \
    -o "$tmp/$name.kin.h5" >/dev/null 2>&1
  for points in all moving; do
    must "$p4d" eval --gt samples/$name/gt_tracks.h5 --pred "$tmp/$name.kin.h5" --points $points \
      --summary "$tmp/$name.kin.$points.json" >/dev/null 2>&1
  done
done
check "track --robot-model: pick 3D-AJ 90.5 / APD 97.8 / OA 96.3 (moving 79.0 / 92.2), drawer 87.9 / 97.1 / 96.9 (moving 83.6 / 94.7)" \
  "$python" - "$tmp" <<'PY'
import json, sys
expected = {("tabletop_pick", "all"): (0.9046, 0.9783, 0.9634), ("tabletop_pick", "moving"): (0.7902, 0.9219, 0.9301),
            ("drawer_open", "all"): (0.8791, 0.9714, 0.9689), ("drawer_open", "moving"): (0.8363, 0.9465, 0.9621)}
for (name, points), (aj, apd, oa) in expected.items():
    m = json.load(open(f"{sys.argv[1]}/{name}.kin.{points}.json"))["camera_mean"]
    got = (m["average_jaccard"], m["average_pts_within"], m["occlusion_accuracy"])
    assert all(abs(g - e) < 0.005 for g, e in zip(got, (aj, apd, oa))), (name, points, got)
    s = json.load(open(f"{sys.argv[1]}/{name}.kin.summary.json"))
    assert s["kinematic_parts"] == 8 and s["kinematic_part_frames"] > 400, s  # the 8 robot bodies, not the objects
PY
mkdir -p "$tmp/kin_bad"
cp -r samples/tabletop_pick/rig.yaml samples/tabletop_pick/masks.yaml samples/tabletop_pick/front \
  samples/tabletop_pick/left samples/tabletop_pick/right "$tmp/kin_bad/"
sed 's/base_yaw/turret/' samples/tabletop_pick/proprio.csv >"$tmp/kin_bad/proprio.csv"
expect_bad_input "track --robot-model: a proprio column that is no joint of the model" \
  "proprio.csv: column 'turret': expected a joint of samples/scenes/tabletop_pick.xml, found none of that name" \
  "$tmp/kb.h5" -- track "$tmp/kin_bad" --robot-model samples/scenes/tabletop_pick.xml -o "$tmp/kb.h5"
rm "$tmp/kin_bad/proprio.csv"
expect_bad_input "track --robot-model: an episode without proprio.csv" \
  "proprio.csv: file: expected the episode's robot joint positions (needed by robot_model), found no such file" \
  "$tmp/kb.h5" -- track "$tmp/kin_bad" --robot-model samples/scenes/tabletop_pick.xml -o "$tmp/kb.h5"
# Sensor-like renders of the same pick demonstration (depth noise 2 mm at 1 m, holes at depth edges, colour noise,
# blur, JPEG 90), scored against the clean ground truth.
must "$p4d" simulate render samples/scenes/tabletop_pick.xml samples/tabletop_pick/states.csv -o "$tmp/noisy" \
  --image-format jpg --jpeg-quality 90 --robot-root-body robot_base --depth-noise-at-1m-m 0.002 \
  --depth-edge-holes-px 1 --color-noise 2 --blur-sigma-px 0.5 --noise-seed 1 >/dev/null 2>&1
must "$p4d" track "$tmp/noisy" --queries samples/tabletop_pick/gt_tracks.h5 -o "$tmp/noisy.h5" >/dev/null 2>&1
must "$p4d" eval --gt samples/tabletop_pick/gt_tracks.h5 --pred "$tmp/noisy.h5" --summary "$tmp/noisy.json" >/dev/null 2>&1
check "track on sensor-like renders: depth noise estimated at 2.0 mm at 1 m (+ 0.2 mm floor), 3D-AJ 77.5 / APD 94.6 / OA 92.8" \
  "$python" - "$tmp" <<'PY'
import json, sys
m = json.load(open(f"{sys.argv[1]}/noisy.json"))["camera_mean"]
s = json.load(open(f"{sys.argv[1]}/noisy.summary.json"))
assert abs(s["depth_noise_at_1m_m"] - 0.002) < 0.0002 and s["depth_noise_floor_m"] < 0.0005, s
assert abs(m["average_jaccard"] - 0.7752) < 0.005, m
assert abs(m["average_pts_within"] - 0.9455) < 0.005 and abs(m["occlusion_accuracy"] - 0.9276) < 0.005, m
PY
# The same sensor-like renders, where the cube is lifted fast (up to 1.3 m/s, 6.5 cm per frame at 20 fps): with parts
# (the row above), and its points tracked alone (--parts none), with and without following the image (issue 24).
must "$p4d" eval --gt samples/tabletop_pick/gt_tracks.h5 --pred "$tmp/noisy.h5" --points moving \
  --summary "$tmp/noisy.moving.json" >/dev/null 2>&1
for follow in off on; do
  must "$p4d" track "$tmp/noisy" --queries samples/tabletop_pick/gt_tracks.h5 --parts none --follow-motion $follow \
    -o "$tmp/noisy_alone_$follow.h5" >/dev/null 2>&1
  for points in all moving; do
    must "$p4d" eval --gt samples/tabletop_pick/gt_tracks.h5 --pred "$tmp/noisy_alone_$follow.h5" --points $points \
      --summary "$tmp/noisy_alone_$follow.$points.json" >/dev/null 2>&1
  done
done
check "sensor-like renders, fast lift: moving points 54.0 with parts; alone 61.9 (moving 22.5), following the image 60.0 (24.2)" \
  "$python" - "$tmp" <<'PY'
import json, sys
expected = {"noisy.moving": (0.5395, 0.8839), "noisy_alone_off.all": (0.6194, 0.8852),
            "noisy_alone_off.moving": (0.2253, 0.7762), "noisy_alone_on.all": (0.6004, 0.8637),
            "noisy_alone_on.moving": (0.2422, 0.7792)}
for name, (aj, oa) in expected.items():
    m = json.load(open(f"{sys.argv[1]}/{name}.json"))["camera_mean"]
    assert abs(m["average_jaccard"] - aj) < 0.005 and abs(m["occlusion_accuracy"] - oa) < 0.005, (name, m)
PY
must "$p4d" sensor "$tmp/noisy" --summary "$tmp/noisy_sensor.json" >/dev/null 2>&1
check "p4d sensor on the sensor-like renders finds the 2 mm x z^2 of depth noise they were given" \
  "$python" - "$tmp/noisy_sensor.json" <<'PY'
import json, sys
for c in json.load(open(sys.argv[1]))["cameras"]:
    assert abs(c["depth_noise_at_1m_m"] - 0.002) < 0.0002 and c["depth_noise_floor_m"] < 0.0005, c
PY
# Disparity quantisation (a Kinect v1's 2.98 mm x z^2, as p4d sensor measured it on the real TUM sequence): rendered
# with it, p4d sensor measures it back from the depth values.
must "$p4d" simulate render samples/scenes/tabletop_pick.xml samples/tabletop_pick/states.csv -o "$tmp/quantised" \
  --max-frames 4 --robot-root-body robot_base --image-format jpg --depth-quantisation-at-1m-m 0.00298 >/dev/null 2>&1
must "$p4d" sensor "$tmp/quantised" --summary "$tmp/quantised_sensor.json" >/dev/null 2>&1
check "render --depth-quantisation-at-1m-m 0.00298: p4d sensor measures 3.0 mm x z^2 in every camera" \
  "$python" - "$tmp/quantised_sensor.json" <<'PY'
import json, sys
for c in json.load(open(sys.argv[1]))["cameras"]:
    assert abs(c["quantisation_at_1m_m"] - 0.00298) < 0.0001, c["quantisation_at_1m_m"]
PY
# A moving camera: the pick scene with a camera on the robot's wrist (looking down past the gripper), rendered with
# the left camera; the rig stores the wrist camera's pose per frame. Tracked the same way; background points stay
# still in the world while the camera moves.
cp -r samples/scenes "$tmp/wrist_scenes"
sed -i 's|            <geom name="wrist_housing"|            <camera name="wrist" pos="0.07 0 0.01" fovy="75"/>\n&|' \
  "$tmp/wrist_scenes/robot_body.xml"
for step in render tracks; do
  if [ $step = render ]; then out=(-o "$tmp/wrist" --image-format jpg --jpeg-quality 90); else
    out=(-o "$tmp/wrist_gt.h5" --cube-center-m -0.1 0 0.25 --cube-side-m 1.2); fi
  must "$p4d" simulate $step "$tmp/wrist_scenes/tabletop_pick.xml" samples/tabletop_pick/states.csv --cameras wrist \
    --cameras left --robot-root-body robot_base "${out[@]}" >/dev/null 2>&1
done
must "$p4d" track "$tmp/wrist" --queries "$tmp/wrist_gt.h5" -o "$tmp/wrist_tracks.h5" >/dev/null 2>&1
must "$p4d" eval --gt "$tmp/wrist_gt.h5" --pred "$tmp/wrist_tracks.h5" --rig "$tmp/wrist/rig.yaml" >/dev/null 2>&1
must "$p4d" eval --gt "$tmp/wrist_gt.h5" --baseline flow --episode "$tmp/wrist" --rig "$tmp/wrist/rig.yaml" \
  --summary "$tmp/wrist_flow.json" >/dev/null 2>&1
check "track with a moving wrist camera: 3D-AJ 74.8 / APD 90.9 / OA 95.6 (naive flow 21.2 / 57.9 / 78.9), background still" \
  "$python" - "$tmp" <<'PY'
import json, sys, yaml
rig = yaml.safe_load(open(sys.argv[1] + "/wrist/rig.yaml"))
assert [c["name"] for c in rig["cameras"]] == ["wrist", "left"], rig["cameras"]
assert rig["cameras"][0]["world_from_camera_file"] == "wrist_poses.txt", rig["cameras"][0]
m = json.load(open(sys.argv[1] + "/wrist_tracks.eval.json"))["camera_mean"]  # eval's default JSON
s = json.load(open(sys.argv[1] + "/wrist_tracks.summary.json"))  # the tracker's summary is kept
f = json.load(open(sys.argv[1] + "/wrist_flow.json"))["camera_mean"]
assert abs(m["average_jaccard"] - 0.7478) < 0.005, m
assert abs(m["average_pts_within"] - 0.9091) < 0.005 and abs(m["occlusion_accuracy"] - 0.9557) < 0.005, m
assert all(m[k] > f[k] for k in ("average_jaccard", "average_pts_within", "occlusion_accuracy")), f
assert s["background_drift_m"] == 0.0 and s["parts"] >= 8, s
PY
# The wrist episode without masks: p4d segment uses the reprojected depth background of its reference frames for the
# moving wrist camera (81.7 through OctoMap, twice as slow) and the depth background for the fixed one; with the robot
# model the tracker then scores 81.3.
without_masks "$tmp/wrist" "$tmp/wrist_auto" rig.yaml wrist_poses.txt timestamps.txt proprio.csv
must "$p4d" segment "$tmp/wrist_auto" -o "$tmp/wrist_auto" --min-depth-m 0.02 \
  --robot-model "$tmp/wrist_scenes/tabletop_pick.xml" >/dev/null 2>&1
must "$p4d" track "$tmp/wrist_auto" --queries "$tmp/wrist_gt.h5" -o "$tmp/wrist_auto.h5" \
  --robot-model "$tmp/wrist_scenes/tabletop_pick.xml" >/dev/null 2>&1
must "$p4d" eval --gt "$tmp/wrist_gt.h5" --pred "$tmp/wrist_auto.h5" --rig "$tmp/wrist/rig.yaml" >/dev/null 2>&1
check "segment a moving camera (reprojected depth background) and track with the robot model: 3D-AJ 81.3 / APD 94.6 / OA 95.9" \
  "$python" - "$tmp" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/wrist_auto/segment_summary.json"))
assert s["foreground_method"] == ["moving depth", "depth"] and s["octomap_voxels"] == 0, s["foreground_method"]
m = json.load(open(sys.argv[1] + "/wrist_auto.eval.json"))["camera_mean"]
assert m["average_jaccard"] > 0.808 and m["average_pts_within"] > 0.941 and m["occlusion_accuracy"] > 0.953, m
PY
without_masks "$tmp/wrist" "$tmp/wrist_bad" rig.yaml wrist_poses.txt  # no proprio.csv
expect_bad_input "segment --robot-model on an episode without proprio.csv" "proprio.csv: file: expected the episode's robot joint positions" \
  "$tmp/wrist_bad/wrist/mask" -- segment "$tmp/wrist_bad" -o "$tmp/wrist_bad" --robot-model "$tmp/wrist_scenes/tabletop_pick.xml"
expect_bad_input "segment: an option out of range" "SegmentOptions.cluster_tolerance_m = 0.001 (must be > voxel_size_m)" \
  "$tmp/wrist_bad/wrist/mask" -- segment "$tmp/wrist_bad" -o "$tmp/wrist_bad" --cluster-tolerance-m 0.001
# User queries (camera, frame, u, v) at two frames: the ground truth's points projected into a camera that sees
# them; the tracker lifts them, tracks them from their own frames and follows the ground truth.
"$python" - "$tmp" <<'PY'
import sys, numpy as np, yaml
from p4d_tracks import read_tracks
g = read_tracks("samples/tabletop_pick/gt_tracks.h5"); G = g.points; V = g.visible_per_camera
cams = yaml.safe_load(open("samples/tabletop_pick/rig.yaml"))["cameras"]
rows, ids = ["camera,frame,u,v"], []
for t, c in ((0, 0), (30, 1)):
    cam = cams[c]; T = np.linalg.inv(np.array(cam["world_from_camera"]))
    for i in np.where(V[c, t])[0][::12]:
        q = T[:3, :3] @ G[t, i] + T[:3, 3]
        u, v = cam["fx"] * q[0] / q[2] + cam["cx"], cam["fy"] * q[1] / q[2] + cam["cy"]
        rows.append("%s,%d,%.3f,%.3f" % (cam["name"], t, u, v))
        ids.append(i)
open(sys.argv[1] + "/pixels.csv", "w").write("\n".join(rows) + "\n")
np.save(sys.argv[1] + "/pixel_ids.npy", np.array(ids))
PY
must "$p4d" track samples/tabletop_pick --query-pixels "$tmp/pixels.csv" -o "$tmp/pixels.h5" >/dev/null 2>&1
check "track --query-pixels: 64 user queries at frames 0 and 30 follow the ground truth (median 2.3 mm, 90 % under 17 mm)" \
  "$python" - "$tmp" <<'PY'
import sys, numpy as np
from p4d_tracks import read_tracks
G = read_tracks("samples/tabletop_pick/gt_tracks.h5").points
f = read_tracks(sys.argv[1] + "/pixels.h5"); P = f.points; ids = np.load(sys.argv[1] + "/pixel_ids.npy")
assert sorted(set(f.query_frame)) == [0, 30] and P.shape == (60, 64, 3)
e = np.linalg.norm(P - G[:, ids], axis=2)
assert np.median(e) < 0.003 and np.percentile(e, 90) < 0.02, (np.median(e), np.percentile(e, 90))
PY
must "$p4d" track samples/tabletop_pick --query-frames 0 30 --num-points 200 -o "$tmp/frames.h5" >/dev/null 2>&1
check "track --query-frames 0 30: 100 points sampled at each frame" "$python" - "$tmp/frames.h5" <<'PY'
import sys, numpy as np
from p4d_tracks import read_tracks
q = read_tracks(sys.argv[1]).query_frame
assert (q == 0).sum() == 100 and (q == 30).sum() == 100, np.bincount(q)
PY
# Bad input: each a one-line error naming the file or field, exit 2, no output.
for k in missing zero mask nodepth; do
  mkdir -p "$tmp/bad/$k"
  cp -r samples/tabletop_pick/rig.yaml samples/tabletop_pick/front samples/tabletop_pick/left \
    samples/tabletop_pick/right "$tmp/bad/$k/"
done
rm "$tmp/bad/missing/left/depth/000031.png"
rm -r "$tmp/bad/nodepth/front/depth" "$tmp/bad/nodepth/left/depth" "$tmp/bad/nodepth/right/depth"
"$python" - "$tmp/bad" <<'PY'
import struct, sys, zlib
def png(path, w, h, depth, row):  # a grey PNG whose rows are all `row`
    def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    data = zlib.compress(b"".join(b"\x00" + row for _ in range(h)))
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, 0, 0, 0, 0))
                           + chunk(b"IDAT", data) + chunk(b"IEND", b""))
png(sys.argv[1] + "/zero/front/depth/000000.png", 320, 240, 16, b"\x00\x00" * 320)
png(sys.argv[1] + "/mask/right/mask/000005.png", 160, 120, 8, b"\x00" * 160)
PY
expect_bad_input "track: a camera with a missing frame" "left/depth: frame 31: expected an image for every frame" \
  "$tmp/b.h5" -- track "$tmp/bad/missing" -o "$tmp/b.h5"
expect_bad_input "track: depth that is all zero" \
  "front/depth/000000.png: depth: expected some valid (non-zero) depth, found all zero" \
  "$tmp/b.h5" -- track "$tmp/bad/zero" -o "$tmp/b.h5"
expect_bad_input "track: a mask of the wrong size" \
  "right/mask/000005.png: mask image size: expected 320x240 (camera 'right' in the rig), found 160x120" \
  "$tmp/b.h5" -- track "$tmp/bad/mask" -o "$tmp/b.h5"
expect_bad_input "track: cameras without depth" "front/depth: folder: expected an image folder, found no such folder" \
  "$tmp/b.h5" -- track "$tmp/bad/nodepth" -o "$tmp/b.h5"
printf 'camera,frame,u,v\nfront,0,160,120\nfront,3,400.5,20\n' >"$tmp/outside.csv"
expect_bad_input "track: a user query outside the image" \
  "outside.csv: query 2: u, v: expected a pixel inside the 320 x 240 image of camera 'front', found (400.500000, 20.000000)" \
  "$tmp/b.h5" -- track samples/tabletop_pick --query-pixels "$tmp/outside.csv" -o "$tmp/b.h5"
printf 'top,0,100,50\n' >"$tmp/camera.csv"
expect_bad_input "track: a user query of an unknown camera" \
  "camera.csv: query 1: camera: expected a camera of the episode's rig, found 'top'" \
  "$tmp/b.h5" -- track samples/tabletop_pick --query-pixels "$tmp/camera.csv" -o "$tmp/b.h5"
must "$p4d" track samples/tabletop_pick -o "$tmp/sampled.h5" >/dev/null 2>&1
check "track: sampled queries, 75 % foreground from the masks, robot and object labels from masks.yaml" \
  "$python" - "$tmp/sampled.h5" <<'PY'
import sys, numpy as np
from p4d_tracks import read_tracks
t = read_tracks(sys.argv[1])
labels = np.bincount(t.label, minlength=4)
assert t.points.shape == (60, 1024, 3)
assert labels[1] == 256 and labels[2] > 300 and labels[3] > 100 and labels[2] + labels[3] == 768, labels
PY
# Memory streams: peak memory of 1200 frames exceeds that of 300 by no more than the tracks arrays grow (900
# frames x 256 points x 15 bytes = 3.5 MB) plus 8 MB of slack.
for frames in 300 1200; do
  must "$p4d" synth "$tmp/long$frames" --width 64 --height 48 --num-frames $frames --num-track-points 16 >/dev/null 2>&1
  must /usr/bin/time -f "%M" -o "$tmp/rss$frames" "$p4d" track "$tmp/long$frames" --num-points 256 -o "$tmp/long$frames.h5" \
    >/dev/null 2>&1
done
check "track: peak memory does not grow with episode length ($(cat "$tmp/rss300") KB at 300 frames, $(cat "$tmp/rss1200") KB at 1200)" \
  test "$(( $(cat "$tmp/rss1200") - $(cat "$tmp/rss300") ))" -lt $(( (3500 + 8000) ))
expect_bad_input "track: queries of another episode" "drawer_open/gt_tracks.h5: frames: expected 60 frames like the episode, found 61" \
  "$tmp/q.h5" -- track samples/tabletop_pick --queries samples/drawer_open/gt_tracks.h5 -o "$tmp/q.h5"

# ---- p4d segment: foreground from a per-pixel depth background model, written into a copy of the episode ----
section segment
mkdir -p "$tmp/seg"
cp -r samples/tabletop_pick/rig.yaml samples/tabletop_pick/front samples/tabletop_pick/left samples/tabletop_pick/right "$tmp/seg/"
rm -rf "$tmp"/seg/*/mask
must "$p4d" segment "$tmp/seg" -o "$tmp/seg" >/dev/null 2>&1
check "segment: every foreground pixel with depth is robot or object (precision 1.0), a fifth of the robot found (its moving parts, off depth edges)" \
  "$python" - "$tmp/seg" <<'PY'
import subprocess, sys
out = subprocess.run(["/usr/bin/python3", "tests/check_segment.py", sys.argv[1], "samples/tabletop_pick", "front",
                      "left", "right"], capture_output=True, text=True, check=True).stdout.split()
values = [float(out[i + 1]) for i in range(len(out)) if out[i] in ("precision", "robot_recall")]
precision, recall = values[0::2], values[1::2]
assert min(precision) > 0.99 and min(recall) > 0.15, out
PY
must "$p4d" track "$tmp/seg" --num-points 256 -o "$tmp/seg_tracks.h5" >/dev/null 2>&1
check "segment: the tracker samples its foreground share from the new masks" "$python" - "$tmp/seg_tracks.h5" <<'PY'
import sys, numpy as np
from p4d_tracks import read_tracks
labels = np.bincount(read_tracks(sys.argv[1]).label, minlength=4)
assert labels[1] == 64 and labels[3] == 192, labels  # no masks.yaml: foreground is "object"
PY
expect_bad_input "segment never overwrites masks" "masks: expected no masks there yet" "" -- segment "$tmp/seg" -o "$tmp/seg"

# ---- bad input ----
section bad_input
expect_bad_input "missing model" "no such file" "$tmp/x.h5" -- simulate tracks "$tmp/none.xml" "$tmp/states.csv" -o "$tmp/x.h5"
head -3 "$tmp/states.csv" >"$tmp/short.csv"
echo "0.5,1,2,3" >>"$tmp/short.csv"
expect_bad_input "states row of the wrong width" "line 4: expected 39 values [time, qpos(20), qvel(18)] or 20 qpos values, found 4" \
  "$tmp/x.h5" -- simulate tracks "$scene" "$tmp/short.csv" -o "$tmp/x.h5"
expect_bad_input "unknown camera" "camera: expected the name of a camera of the model, found 'top'" "$tmp/x.h5" -- \
  simulate tracks "$scene" "$tmp/states.csv" --cameras top -o "$tmp/x.h5"
expect_bad_input "unknown robot body" "robot_root_body: expected the name of a body of the model" "$tmp/x.h5" -- \
  simulate tracks "$scene" "$tmp/states.csv" --robot-root-body arm0 -o "$tmp/x.h5"
expect_bad_input "render into a folder of something else" "not empty and not a rendered episode" "" -- \
  simulate render "$scene" "$tmp/states.csv" -o samples/scenes
printf 'format_version: 1\nfps: 20\nkeyframes:\n  - {t: 1, joints: {elbow: 1}}\n' >"$tmp/motion.yaml"
expect_bad_input "motion script with an unknown joint" "joint: expected a joint of the model (motion keyframes), found 'elbow'" \
  "$tmp/m.csv" -- simulate script "$scene" "$tmp/motion.yaml" -o "$tmp/m.csv"
sed 's/tag_size_m: 0.04/tag_size_m: 40/' samples/scenes/apriltag_board.yaml >"$tmp/mm.yaml"
expect_bad_input "target size in millimetres" "millimetres by mistake" "$tmp/mm.png" -- target "$tmp/mm.yaml" -o "$tmp/mm.png"
expect_bad_input "malformed MJCF" "expected a well-formed MJCF document" "$tmp/x.h5" -- \
  simulate tracks samples/scenes/tabletop_pick_motion.yaml "$tmp/states.csv" -o "$tmp/x.h5"
expect_bad_input "render --png-compression out of [0, 9]" "SimEpisodeOptions.png_compression = 10 (must be in [0, 9])" \
  "$tmp/pngbad" -- simulate render "$scene" "$tmp/states.csv" -o "$tmp/pngbad" --png-compression 10
expect_bad_input "target --png-compression out of [0, 9]" "PngOptions.png_compression = -2 (must be in [0, 9])" \
  "$tmp/pngbad.png" -- target samples/scenes/apriltag_board.yaml -o "$tmp/pngbad.png" --png-compression -2

finish
