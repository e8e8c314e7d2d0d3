#!/usr/bin/env bash
# End-to-end tests of p4d annotate (masks -> tracking -> tracks.h5, PLY, overlays, summary; resume; options file)
# and p4d viz. Usage: tests/annotate_test.sh PATH/TO/p4d
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$(dirname "$0")/.."
export PYTHONPATH=$PWD/python  # tracks files are read with python/p4d_tracks, the project's one Python reader
pick=samples/tabletop_pick

# ---- with the ground truth's queries: the tracker's numbers, every output ----
section gt_queries
must "$p4d" annotate "$pick" --queries "$pick/gt_tracks.h5" -o "$tmp/a" >/dev/null 2>&1
must "$p4d" eval --gt "$pick/gt_tracks.h5" --pred "$tmp/a/tracks.h5" --summary "$tmp/a_eval.json" >/dev/null 2>&1
check "annotate = track on the pick sample: 3D-AJ 82.4, OA 95.2 (the tracker's regression numbers)" \
  "$python" - "$tmp/a_eval.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["camera_mean"]
assert abs(m["average_jaccard"] - 0.8242) < 0.005 and abs(m["occlusion_accuracy"] - 0.9516) < 0.005, m
PY
check "annotate writes tracks.h5, tracks.ply, a video and 3 stills per camera, summary.json (masks from the episode)" \
  "$python" - "$tmp/a" <<'PY'
import json, os, sys
out = sys.argv[1]
s = json.load(open(out + "/summary.json"))
assert s["masks"] == "episode", s["masks"]
names = sorted(os.listdir(out + "/overlay"))
expected = sorted([f"{c}.mp4" for c in ("front", "left", "right")] + [f"{c}.stats.json" for c in ("front", "left", "right")] +
                  [f"{c}_{f}.png" for c in ("front", "left", "right") for f in (0, 30, 59)])
assert names == expected, names
assert s["overlay"]["files_written"] == 12
assert all(0.2 < v < 1.0 for v in s["overlay"]["visible_drawn_fraction"]), s["overlay"]
assert os.path.getsize(out + "/tracks.ply") > 100000 and s["track"]["points"] == 1024
PY
for points in moving occluded; do
  must "$p4d" eval --gt "$pick/gt_tracks.h5" --pred "$tmp/a/tracks.h5" --points $points --summary "$tmp/a_$points.json" \
    >/dev/null 2>&1
  must "$p4d" eval --gt "$pick/gt_tracks.h5" --baseline static --points $points --summary "$tmp/s_$points.json" >/dev/null 2>&1
done
must "$p4d" eval --gt "$pick/gt_tracks.h5" --baseline flow --summary "$tmp/flow.json" >/dev/null 2>&1
check "eval --baseline flow: naive single-camera flow chaining scores 3D-AJ 31.8, OA 80.3 on the pick sample" \
  "$python" - "$tmp/flow.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["camera_mean"]
assert abs(m["average_jaccard"] - 0.3177) < 0.005 and abs(m["occlusion_accuracy"] - 0.8025) < 0.005, m
PY
check "eval --points: 331 moving points (3D-AJ 56.3, static 10.5), 565 occluded (40.0, static 4.5)" \
  "$python" - "$tmp" <<'PY'
import json, sys
for points, count, ours, static in (("moving", 331, 0.5626, 0.1053), ("occluded", 565, 0.3999, 0.0452)):
    a = json.load(open(f"{sys.argv[1]}/a_{points}.json"))
    s = json.load(open(f"{sys.argv[1]}/s_{points}.json"))
    assert a["points_scored"] == count == s["points_scored"], (points, a["points_scored"])
    assert abs(a["camera_mean"]["average_jaccard"] - ours) < 0.005, (points, a["camera_mean"])
    assert abs(s["camera_mean"]["average_jaccard"] - static) < 0.0005, (points, s["camera_mean"])
PY
must cp "$tmp/a/tracks.h5" "$tmp/a_tracks.h5"
must cp "$tmp/a/summary.json" "$tmp/a_summary.json"
must "$p4d" annotate "$pick" --queries "$pick/gt_tracks.h5" -o "$tmp/a" >/dev/null 2>&1
check "annotate started again keeps the tracks, the viewer and the overlays (nothing redone), its summary keeps their numbers" \
  "$python" - "$tmp/a" "$tmp/a_summary.json" <<'PY'
import json, sys
s, first = json.load(open(sys.argv[1] + "/summary.json")), json.load(open(sys.argv[2]))
assert s["track"] == first["track"] and s["view"] == first["view"], (s["track"], first["track"])
assert s["overlay"]["files_written"] == 0, s["overlay"]
PY
check "... and the kept tracks file is byte-identical" cmp -s "$tmp/a/tracks.h5" "$tmp/a_tracks.h5"
expect_bad_input "annotate refuses a folder made with other options" "those of an earlier run" "" -- \
  annotate "$pick" --queries "$pick/gt_tracks.h5" --lk-levels 2 -o "$tmp/a"

# ---- depth-background masks, sampled queries, an options file ----
section depth_masks
printf '[annotate]\nnum-points = 256\noverlay-num-stills = 1\n' >"$tmp/options.ini"
must "$p4d" annotate "$pick" --masks segment --options "$tmp/options.ini" -o "$tmp/d" >/dev/null 2>&1
check "annotate --masks segment segments (instances as rigid parts), samples 256 queries (options file) with 3/4 on the foreground" \
  "$python" - "$tmp/d" <<'PY'
import json, os, sys
from p4d_tracks import read_tracks
out = sys.argv[1]
s = json.load(open(out + "/summary.json"))
assert s["masks"] == "segment" and all(0.005 < f < 0.3 for f in s["segment"]["foreground_fraction"]), s.get("segment")
assert sorted(os.listdir(out + "/masks")) == ["front", "left", "masks.yaml", "right", "stage_summary.json"]
# Instances: the segmentation's rigid values are the tracker's parts.
rigid = [v for v in s["segment"]["values"] if v["rigid"]]
assert s["segment"]["plane_found"] and rigid and s["track"]["parts"] >= 1, (s["segment"], s["track"]["parts"])
assert len(os.listdir(out + "/masks/front/mask")) == 60
assert s["track"]["points"] == 256 and s["track"]["foreground_points"] == 192, s["track"]
assert read_tracks(out + "/tracks.h5").points.shape == (60, 256, 3)
assert len([n for n in os.listdir(out + "/overlay") if n.endswith(".png")]) == 3
PY

# ---- the frame cache: each frame decoded once for all stages, the same outputs as decoding in every stage ----
section frame_cache
printf '[annotate]\nnum-points = 256\noverlay-num-stills = 1\n' >"$tmp/options.ini"
must "$p4d" annotate "$pick" --masks segment --options "$tmp/options.ini" -o "$tmp/cached" >/dev/null 2>&1
must "$p4d" annotate "$pick" --masks segment --options "$tmp/options.ini" --frame-cache-mb 0 -o "$tmp/uncached" \
  >/dev/null 2>&1
check "annotate with the frame cache (default) = without it (--frame-cache-mb 0): masks, tracks, PLY, overlays, page" \
  "$python" - "$tmp/cached" "$tmp/uncached" <<'PY'
import filecmp, json, os, sys
import numpy as np
from p4d_tracks import read_tracks
a, b = sys.argv[1], sys.argv[2]
files = sorted(os.path.relpath(os.path.join(d, f), a) for d, _, fs in os.walk(a) for f in fs)
assert files == sorted(os.path.relpath(os.path.join(d, f), b) for d, _, fs in os.walk(b) for f in fs)
for f in files:
    if f not in ("summary.json", "tracks.h5", ".p4d_annotate"):
        assert filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f
ta, tb = read_tracks(a + "/tracks.h5"), read_tracks(b + "/tracks.h5")
assert np.array_equal(ta.points, tb.points) and np.array_equal(ta.visible, tb.visible)
c = json.load(open(a + "/summary.json"))["frame_cache"]
assert "frame_cache" not in json.load(open(b + "/summary.json"))
# 3 cameras x 60 frames: depth, colour and masks stored once each (a mask as segmentation writes it: the tracker
# and the overlays find it there; this sample drops no short instance, which would store its rewritten masks
# again); every later stage's reads are hits.
print(c)
assert c["images_stored"] == 3 * 60 * 3 and c["images_not_stored"] == 0 and c["hits"] >= 2 * c["images_stored"], c
assert 0 < c["stored_mb"] < c["raw_mb"] / 2, c  # renders compress with LZ4 (a quarter here)
PY
# The budget and a missing temporary folder on the small synthetic sample (12 frames x 2 cameras): quicker.
synthetic=samples/synthetic_tabletop
must "$p4d" annotate "$synthetic" --masks segment --options "$tmp/options.ini" --frame-cache-mb 0 -o "$tmp/s_uncached" \
  >/dev/null 2>&1
must "$p4d" annotate "$synthetic" --masks segment --options "$tmp/options.ini" --frame-cache-mb 1 -o "$tmp/small" \
  >/dev/null 2>&1
check "annotate --frame-cache-mb 1: frames past the budget are decoded again, the same tracks" \
  "$python" - "$tmp/small" "$tmp/s_uncached" <<'PY'
import json, sys
import numpy as np
from p4d_tracks import read_tracks
c = json.load(open(sys.argv[1] + "/summary.json"))["frame_cache"]
assert c["images_stored"] > 0 and c["images_not_stored"] > 0 and c["stored_mb"] <= 1, c
ta, tb = read_tracks(sys.argv[1] + "/tracks.h5"), read_tracks(sys.argv[2] + "/tracks.h5")
assert np.array_equal(ta.points, tb.points) and np.array_equal(ta.visible, tb.visible)
PY
must env TMPDIR="$tmp/no_such_folder" "$p4d" annotate "$synthetic" --masks segment --options "$tmp/options.ini" \
  -o "$tmp/no_tmp" >/dev/null 2>&1
check "annotate with no temporary folder to write: nothing cached, the same tracks" \
  "$python" - "$tmp/no_tmp" "$tmp/s_uncached" <<'PY'
import json, sys
import numpy as np
from p4d_tracks import read_tracks
c = json.load(open(sys.argv[1] + "/summary.json"))["frame_cache"]
assert c["images_stored"] == 0 and c["hits"] == 0 and c["images_not_stored"] > 0, c
ta, tb = read_tracks(sys.argv[1] + "/tracks.h5"), read_tracks(sys.argv[2] + "/tracks.h5")
assert np.array_equal(ta.points, tb.points) and np.array_equal(ta.visible, tb.visible)
PY

# ---- no masks at all: annotate segments (instances, the robot's bodies from its model) and tracks with the model ----
section no_masks
without_masks "$pick" "$tmp/bare" rig.yaml proprio.csv timestamps.txt
must "$p4d" annotate "$tmp/bare" --queries "$pick/gt_tracks.h5" --robot-model samples/scenes/tabletop_pick.xml \
  --overlay-num-stills 0 -o "$tmp/r" >/dev/null 2>&1
must "$p4d" eval --gt "$pick/gt_tracks.h5" --pred "$tmp/r/tracks.h5" --summary "$tmp/r_eval.json" >/dev/null 2>&1
check "annotate --robot-model on an episode without masks: 8 robot bodies segmented and posed by kinematics, 3D-AJ 85.0" \
  "$python" - "$tmp/r" "$tmp/r_eval.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
assert s["masks"] == "segment", s["masks"]
robot = [v for v in s["segment"]["values"] if v["label"] == "robot"]
assert len(robot) == 8 and s["track"]["kinematic_parts"] == 8, (robot, s["track"]["kinematic_parts"])
m = json.load(open(sys.argv[2]))["camera_mean"]
assert m["average_jaccard"] > 0.845 and m["occlusion_accuracy"] > 0.941, m
PY

# ---- every camera moving: the synthetic sample with its cameras declared moving (a pose per frame, all equal), no
# masks. annotate segments through the OctoMap of the first frames (freed space included; --segment-foreground
# octomap: the default reprojected depth background scores 55.7 here, as the box and the sphere stand in most of its
# reference frames) and tracks: 3D-AJ 76.7, where tracking without masks scores 57.0 ----
section moving_cameras
mkdir -p "$tmp/moving"
"$python" - "$tmp/moving" <<'PY'
import sys, yaml
import numpy as np
rig = yaml.safe_load(open("samples/synthetic_tabletop/rig.yaml"))
for cam in rig["cameras"]:
    T = np.array(cam.pop("world_from_camera"), dtype=float)
    R = T[:3, :3]
    w = np.sqrt(max(0.0, 1 + np.trace(R))) / 2
    q = [np.copysign(np.sqrt(max(0.0, 1 + 2 * R[i, i] - np.trace(R))) / 2, R[(i + 2) % 3, (i + 1) % 3] - R[(i + 1) % 3, (i + 2) % 3])
         for i in range(3)]
    with open(f"{sys.argv[1]}/{cam['name']}_poses.txt", "w") as f:
        for frame in range(12):
            f.write(f"{frame} {T[0, 3]!r} {T[1, 3]!r} {T[2, 3]!r} {q[0]!r} {q[1]!r} {q[2]!r} {w!r}\n")
    cam["world_from_camera_file"] = f"{cam['name']}_poses.txt"
yaml.safe_dump(rig, open(sys.argv[1] + "/rig.yaml", "w"), sort_keys=False)
PY
without_masks samples/synthetic_tabletop "$tmp/moving"  # rig.yaml and pose files written above
must "$p4d" annotate "$tmp/moving" --queries samples/synthetic_tabletop/gt_tracks.h5 --overlay-num-stills 0 \
  --segment-foreground octomap -o "$tmp/m" >/dev/null 2>&1
must "$p4d" eval --gt samples/synthetic_tabletop/gt_tracks.h5 --pred "$tmp/m/tracks.h5" --rig "$tmp/moving/rig.yaml" \
  --summary "$tmp/m_eval.json" >/dev/null 2>&1
check "annotate with every camera moving: OctoMap masks (freed space), 2 rigid parts, 3D-AJ 76.7 (57.0 without masks)" \
  "$python" - "$tmp/m" "$tmp/m_eval.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
assert s["segment"]["foreground_method"] == ["octomap", "octomap"], s["segment"]["foreground_method"]
assert s["segment"]["octomap_freed_voxels"] > 100 and s["track"]["parts"] == 2, (s["segment"], s["track"]["parts"])
m = json.load(open(sys.argv[2]))["camera_mean"]
assert m["average_jaccard"] > 0.762 and m["occlusion_accuracy"] > 0.911, m
PY

# ---- TAPVid-3D npz: written for numpy, read back from numpy's compressed files ----
section npz
must "$p4d" export "$pick/gt_tracks.h5" --camera front -o "$tmp/front.npz" >/dev/null 2>&1
# The ground truth as a TAPVid-3D npz: scoring a prediction against it gives the front camera's scores of the HDF5
# ground truth exactly.
must "$p4d" track "$pick" --num-points 64 --queries "$pick/gt_tracks.h5" -o "$tmp/npz_pred.h5" >/dev/null 2>&1
must "$p4d" eval --gt "$tmp/front.npz" --gt-camera front --rig "$pick/rig.yaml" --pred "$tmp/npz_pred.h5" \
  --summary "$tmp/npz_gt.json" >/dev/null 2>&1
must "$p4d" eval --gt "$pick/gt_tracks.h5" --pred "$tmp/npz_pred.h5" --summary "$tmp/h5_gt.json" >/dev/null 2>&1
check "eval --gt a TAPVid-3D npz: the front camera's 3D-AJ / APD / OA of the HDF5 ground truth, exactly" \
  "$python" - "$tmp/npz_gt.json" "$tmp/h5_gt.json" <<'PY'
import json, sys
npz, h5 = (json.load(open(p))["cameras"] for p in sys.argv[1:3])
assert list(npz) == ["front"], list(npz)
for k in ("average_jaccard", "average_pts_within", "occlusion_accuracy"):
    assert abs(npz["front"][k] - h5["front"][k]) < 1e-9, (k, npz["front"][k], h5["front"][k])
PY
expect_bad_input "eval --gt an npz without --gt-camera" "expected the rig and the camera whose frame the .npz ground truth is in" \
  "$tmp/npz_bad.json" -- eval --gt "$tmp/front.npz" --rig "$pick/rig.yaml" --pred "$tmp/npz_pred.h5" --summary "$tmp/npz_bad.json"
check "export .npz: TAPVid-3D arrays in the front camera's frame, as numpy reads them" \
  "$python" - "$tmp/front.npz" "$pick/gt_tracks.h5" "$tmp/front_compressed.npz" "$tmp/no_visibility.npz" <<'PY'
import sys, numpy as np
from p4d_tracks import read_tracks
z = np.load(sys.argv[1])
assert sorted(z.files) == ["extrinsics_w2c", "fx_fy_cx_cy", "queries_xyt", "tracks_XYZ", "visibility"], z.files
xyz, vis, q, w2c = z["tracks_XYZ"], z["visibility"], z["queries_xyt"], z["extrinsics_w2c"]
assert xyz.dtype == np.float64 and xyz.shape == (60, 1024, 3) and vis.dtype == bool and q.shape == (1024, 3)
t = read_tracks(sys.argv[2])
world = t.points.astype(np.float64)
assert np.array_equal(vis, t.visible_per_camera[t.camera_names.index("front")])
assert np.array_equal(q[:, 2], t.query_frame)
cam = np.einsum("tij,tnj->tni", w2c[:, :3, :3], world) + w2c[:, None, :3, 3]
assert np.abs(cam - xyz).max() < 1e-6, np.abs(cam - xyz).max()
fx, fy, cx, cy = z["fx_fy_cx_cy"]
t = q[:, 2].astype(int)
pix = cam[t, np.arange(1024)]
assert np.abs(fx * pix[:, 0] / pix[:, 2] + cx - q[:, 0]).max() < 1e-2
np.savez_compressed(sys.argv[3], tracks_XYZ=xyz.astype(np.float32), visibility=vis, queries_xyt=q)
np.savez(sys.argv[4], tracks_XYZ=xyz, queries_xyt=q)
PY
must "$p4d" eval --gt "$pick/gt_tracks.h5" --pred "$tmp/front_compressed.npz" --pred-camera front --cameras front \
  --summary "$tmp/npz_eval.json" >/dev/null 2>&1
check "eval reads a compressed float32 npz (no extrinsics): the front camera's ground truth scores 100" \
  "$python" - "$tmp/npz_eval.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["cameras"]["front"]
assert m["average_jaccard"] > 0.9999 and m["occlusion_accuracy"] == 1.0, m
PY
expect_bad_input "eval: an npz without visibility" "visibility: expected an array, found none" "$tmp/bad_eval.json" -- \
  eval --gt "$pick/gt_tracks.h5" --pred "$tmp/no_visibility.npz" --pred-camera front --summary "$tmp/bad_eval.json"

# ---- p4d viz and bad input ----
section viz
must "$p4d" viz samples/synthetic_tabletop samples/synthetic_tabletop/gt_tracks.h5 -o "$tmp/v" --num-stills 2 >/dev/null 2>&1
check "viz writes an H.264 video and 2 stills (doubled: 640x480) per camera" "$python" - "$tmp/v" <<'PY'
import json, os, struct, sys
out = sys.argv[1]
names = sorted(n for n in os.listdir(out) if n.endswith((".mp4", ".png")))
assert names == ["cam0.mp4", "cam0_0.png", "cam0_11.png", "cam1.mp4", "cam1_0.png", "cam1_11.png"], names
assert json.load(open(out + "/viz_summary.json"))["codec"] == "h264"
with open(out + "/cam0_11.png", "rb") as f:
    width, height = struct.unpack(">II", f.read(24)[16:24])  # the PNG header's IHDR size
assert (width, height) == (640, 480), (width, height)
with open(out + "/cam0.mp4", "rb") as f:
    head = f.read(4096)
assert b"ftyp" in head[:16] and b"avc1" in open(out + "/cam0.mp4", "rb").read(), "not an H.264 MP4"
PY
expect_bad_input "viz: tracks of another episode" "gt_tracks.h5: frames: expected 12 frames (as episode samples/synthetic_tabletop), found 60" "$tmp/vbad" -- \
  viz samples/synthetic_tabletop "$pick/gt_tracks.h5" -o "$tmp/vbad"
without_masks samples/synthetic_tabletop "$tmp/nomask_episode" rig.yaml
expect_bad_input "annotate --masks episode on an episode without masks" "masks for every camera" "" -- \
  annotate "$tmp/nomask_episode" --masks episode -o "$tmp/nomask"
finish
