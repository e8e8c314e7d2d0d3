#!/usr/bin/env bash
# End-to-end tests of p4d batch (annotate over a dataset): a folder of episodes and a CSV manifest, a failing entry
# recorded and the rest done, a rerun that redoes only what is missing, parallel workers matching one at a time;
# robomimic HDF5 demos as episodes (made from the pick sample by tests/make_robomimic_file.cc), a batch over such a
# file gathering its demos' tracks, and the tracks joined to a LeRobot-style dataset by (episode, frame).
# Usage: tests/batch_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"

printf '[annotate]\noverlay-num-stills = 0\nnum-points = 128\n' >"$tmp/annotate.ini"

section folder
# Three copies of the synthetic sample; one has a depth image missing (annotate refuses it: exit 2).
mkdir -p "$tmp/data"
for name in ep_a ep_b ep_bad; do cp -r samples/synthetic_tabletop "$tmp/data/$name"; done
chmod -R u+w "$tmp/data"
rm "$tmp/data/ep_bad/cam0/depth/000003.png"
rc=0
if in_section; then
  "$p4d" batch "$tmp/data" -o "$tmp/out" --jobs 2 --annotate-options "$tmp/annotate.ini" >/dev/null 2>"$tmp/batch.err"
  rc=$?
fi
check "batch: exit 3 when an entry failed, the others done" test "$rc" -eq 3
check "batch index: 2 done (12 frames, 128 points each), ep_bad failed with annotate's one-line error" \
  "$python" - "$tmp/out/index.json" <<'PY'
import json, sys
i = json.load(open(sys.argv[1]))
e = {x["key"]: x for x in i["entries"]}
assert (i["done"], i["failed"], i["pending"]) == (2, 1, 0), i
assert all(e[k]["status"] == "done" and e[k]["frames"] == 12 and e[k]["points"] == 128 for k in ("ep_a", "ep_b")), e
assert e["ep_bad"]["status"] == "failed" and "ep_bad/cam0/depth" in e["ep_bad"]["error"], e["ep_bad"]
PY
# The same entry run by p4d annotate itself gives the same tracks.
must "$p4d" annotate "$tmp/data/ep_a" -o "$tmp/direct" --options "$tmp/annotate.ini" >/dev/null 2>&1
check "batch entry's tracks equal p4d annotate's on the same episode" "$python" - "$tmp/out/ep_a/tracks.h5" \
  "$tmp/direct/tracks.h5" <<'PY'
import h5py, numpy as np, sys
a, b = (h5py.File(p) for p in sys.argv[1:3])
assert all(np.array_equal(a[k][()], b[k][()]) for k in ("points", "visible", "visible_per_camera")), "tracks differ"
PY
check "batch entry's tracks.h5 names the program that made it (its command_line), not /proc/self/exe" \
  "$python" - "$tmp/out/ep_a/tracks.h5" "$(readlink -f "$p4d")" <<'PY'
import h5py, sys
line = h5py.File(sys.argv[1]).attrs["command_line"]
line = line.decode() if isinstance(line, bytes) else line
assert line.startswith(sys.argv[2] + " annotate "), line
PY
# Rerun after the bad entry is fixed: the finished entries are kept (not rewritten), the failed one is done.
stamp=""
if in_section; then
  cp samples/synthetic_tabletop/cam0/depth/000003.png "$tmp/data/ep_bad/cam0/depth/"
  stamp=$(stat -c %Y "$tmp/out/ep_a/tracks.h5")
  sleep 1  # a rewrite would change the modification time
fi
must "$p4d" batch "$tmp/data" -o "$tmp/out" --jobs 2 --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
check "batch rerun: finished entries kept as they were, the fixed one done" "$python" - "$tmp/out/index.json" \
  "$(stat -c %Y "$tmp/out/ep_a/tracks.h5" 2>/dev/null)" "$stamp" <<'PY'
import json, sys
i = json.load(open(sys.argv[1]))
e = {x["key"]: x["status"] for x in i["entries"]}
assert e == {"ep_a": "kept", "ep_b": "kept", "ep_bad": "done"} and i["failed"] == 0, e
assert sys.argv[2] == sys.argv[3], "ep_a was rewritten"
PY

printf '[annotate]\noverlay-num-stills = 0\nnum-points = 64\n' >"$tmp/other.ini"
expect_bad_input "batch rerun with other annotate options: refused, nothing touched" \
  "expected the annotate options of this run" "" -- batch "$tmp/data" -o "$tmp/out" --annotate-options "$tmp/other.ini"

section kill
# kill -9 of the batch and its workers while it runs, then a rerun: only the rest is done, and every entry's outputs
# are byte-identical to an uninterrupted run's into the same folder.
mkdir -p "$tmp/kdata"
for name in k1 k2 k3; do cp -r samples/synthetic_tabletop "$tmp/kdata/$name"; done
chmod -R u+w "$tmp/kdata"
must "$p4d" batch "$tmp/kdata" -o "$tmp/kout" --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
if in_section; then
  mv "$tmp/kout" "$tmp/kref"
  setsid "$p4d" batch "$tmp/kdata" -o "$tmp/kout" --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1 &
  batch_pid=$!
  for _ in $(seq 200); do [ -f "$tmp/kout/k1/summary.json" ] && break; sleep 0.05; done
  kill -9 -- "-$batch_pid" 2>/dev/null
  wait "$batch_pid" 2>/dev/null
fi
check "batch killed (kill -9) after its first entry: that entry complete, not all" \
  "$python" -c "import json, sys; i = json.load(open(sys.argv[1])); assert i['done'] < 3, i" "$tmp/kout/index.json"
must "$p4d" batch "$tmp/kdata" -o "$tmp/kout" --annotate-options "$tmp/annotate.ini" >/dev/null 2>"$tmp/krerun.err"
check "batch rerun after kill -9: k1 kept, every output byte-identical to the uninterrupted run" \
  bash -c 'grep -q "3 of 3 entries done" "$1/krerun.err" && python3 -c "import json,sys; e={x[\"key\"]: x[\"status\"] for x in json.load(open(sys.argv[1]))[\"entries\"]}; assert e[\"k1\"] == \"kept\", e" "$1/kout/index.json" && for k in k1 k2 k3; do for f in tracks.h5 tracks.ply summary.json; do cmp -s "$1/kref/$k/$f" "$1/kout/$k/$f" || { echo "$k/$f differs"; exit 1; }; done; done' _ "$tmp"

section train
# The training side takes the dataset index: its finished entries' episodes and tracks.
mkdir -p "$tmp/pdata"
for name in p1 p2; do cp -r samples/tabletop_pick "$tmp/pdata/$name"; done
chmod -R u+w "$tmp/pdata"
must "$p4d" batch "$tmp/pdata" -o "$tmp/pout" --jobs 2 --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
must "$p4d" windows "$tmp/pout/index.json" -o "$tmp/pw.h5" >"$tmp/pw.out" 2>&1
must "$p4d" windows "$tmp/pdata/p1" --tracks "$tmp/pout/p1/tracks.h5" -o "$tmp/pw1.h5" >"$tmp/pw1.out" 2>&1
check "p4d windows on a batch index: both entries' windows (120 = 2 x 60 of one episode)" \
  bash -c 'grep -q "120 windows" "$1" && grep -q " 60 windows" "$2"' _ "$tmp/pw.out" "$tmp/pw1.out"
check "python: p4d_tracks.read_index and TrackWindowDataset.from_index read the same 2 entries, 120 windows" \
  env PYTHONPATH="$root/python" "$python" - "$tmp/pout/index.json" "$tmp/pw.h5" <<'PY'
import sys, h5py, p4d_tracks
entries = p4d_tracks.read_index(sys.argv[1])
assert [e.rsplit("/", 1)[1] for e, _ in entries] == ["p1", "p2"] and all(t.endswith("tracks.h5") for _, t in entries), entries
windows = sum(len(p4d_tracks.EpisodeWindows(e, t, p4d_tracks.WindowOptions())) for e, t in entries)
assert windows == 120, windows
try:
    from p4d_tracks import TrackWindowDataset
    assert len(TrackWindowDataset.from_index(sys.argv[1])) == 120
except ImportError:
    pass  # torch absent: the numpy reader alone
PY

section manifest
mkdir -p "$tmp/m"
cp -r samples/synthetic_tabletop "$tmp/m/one"
printf 'path,key\n# the sample twice, under two keys\none,first\n%s,second\n' "$tmp/m/one" >"$tmp/m/list.csv"
must "$p4d" batch "$tmp/m/list.csv" -o "$tmp/mout" --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
check "batch over a CSV manifest: relative and absolute paths, keys as output folders, the same episode's same tracks" \
  "$python" - "$tmp/mout/first/tracks.h5" "$tmp/mout/second/tracks.h5" "$tmp/mout/index.json" <<'PY'
import h5py, json, sys
import numpy as np
a, b = (h5py.File(p, "r") for p in sys.argv[1:3])
assert a["points"].shape == (12, 128, 3), a["points"].shape
assert all(np.array_equal(a[k][()], b[k][()]) for k in ("points", "visible", "visible_per_camera")), "tracks differ"
entries = {e["key"]: e["status"] for e in json.load(open(sys.argv[3]))["entries"]}
assert entries == {"first": "done", "second": "done"}, entries
PY
printf 'entries:\n  - path: one\n    key: from_yaml\n' >"$tmp/m/list.yaml"
must "$p4d" batch "$tmp/m/list.yaml" -o "$tmp/myout" --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
check "batch over a YAML manifest: its key as the output folder, the CSV manifest's tracks" \
  "$python" - "$tmp/myout/from_yaml/tracks.h5" "$tmp/mout/first/tracks.h5" <<'PY'
import h5py, sys
import numpy as np
a, b = (h5py.File(p, "r") for p in sys.argv[1:3])
assert np.array_equal(a["points"][()], b["points"][()]), "tracks differ"
PY
must "$p4d" batch "$tmp/m/list.csv" -o "$tmp/dry" --slurm-dry-run --slurm-shards 2 --slurm-mem 4G \
  --slurm-time 01:00:00 --annotate-options "$tmp/annotate.ini" >"$tmp/dry.out" 2>&1
check "batch --slurm-dry-run: prints the array (2 shards, memory, time) and merge scripts, writes nothing" \
  bash -c 'grep -q "^#SBATCH --array=0-1$" "$1" && grep -q "^#SBATCH --mem=4G$" "$1" && grep -q "^#SBATCH --time=01:00:00$" "$1" &&
    grep -q -- "--shard \"\$SLURM_ARRAY_TASK_ID/2\" --jobs 1$" "$1" && grep -q -- " --merge$" "$1" && test ! -e "$2"' \
  _ "$tmp/dry.out" "$tmp/dry"
printf 'one,../escape\n' >"$tmp/m/bad.csv"
expect_bad_input "batch: a manifest key that is no folder name" "key: expected a folder name" "$tmp/mbad" -- \
  batch "$tmp/m/bad.csv" -o "$tmp/mbad"
printf 'one,a\none,a\n' >"$tmp/m/twice.csv"
expect_bad_input "batch: a key twice" "expected one entry per key, found 'a' twice" "$tmp/mbad" -- \
  batch "$tmp/m/twice.csv" -o "$tmp/mbad"

section robomimic
# The pick sample as a robomimic demo: metric depth top-down (robomimic's --depth conversion) and raw robosuite's
# z-buffer bottom-up (near 0.02 m, far 100 m); a second demo copied from the first.
make_file=$(dirname "$p4d")/../tests/make_robomimic_file
must "$make_file" samples/tabletop_pick "$tmp/pick.hdf5" demo_0 metric
must "$make_file" samples/tabletop_pick "$tmp/pickz.hdf5" demo_0 zbuffer 0.02 100
must "$python" -c "import h5py, sys; f = h5py.File(sys.argv[1], 'a'); f.copy('data/demo_0', 'data/demo_1')" "$tmp/pick.hdf5"
printf '[annotate]\noverlay-num-stills = 0\nnum-points = 128\nmasks = segment\n' >"$tmp/robo.ini"
must "$p4d" annotate samples/tabletop_pick -o "$tmp/rfolder" --options "$tmp/robo.ini" >/dev/null 2>&1
must "$p4d" annotate "$tmp/pick.hdf5#demo_0" -o "$tmp/rmetric" --options "$tmp/robo.ini" >/dev/null 2>&1
must "$p4d" annotate "$tmp/pickz.hdf5#demo_0" -o "$tmp/rz" --options "$tmp/robo.ini" --robomimic-znear-m 0.02 \
  --robomimic-zfar-m 100 >/dev/null 2>&1
same_tracks() {
  "$python" - "$@" <<'PY'
import h5py, numpy as np, sys
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
a, b = (a[sys.argv[3]] if len(sys.argv) > 3 else a), b
for k in ("points", "visible", "visible_per_camera"):
    assert np.array_equal(a[k][()], b[k][()]), k + " differs"
PY
}
export -f same_tracks
export python
check "robomimic demo (metric depth, top-down) annotated straight from the HDF5: the episode folder's tracks exactly" \
  same_tracks "$tmp/rmetric/tracks.h5" "$tmp/rfolder/tracks.h5"
check "robomimic demo (raw z-buffer, bottom-up, near/far given): the episode folder's tracks exactly" \
  same_tracks "$tmp/rz/tracks.h5" "$tmp/rfolder/tracks.h5"
check "p4d info says which depth encoding it detected" bash -c \
  '"$1" info "$2#demo_0" 2>/dev/null | grep -q "depth    metric, top-down (robomimic dataset_states_to_obs --depth; detected)" &&
   "$1" info "$3#demo_0" --robomimic-znear-m 0.02 --robomimic-zfar-m 100 2>/dev/null | grep -q "normalised z-buffer, bottom-up"' \
  _ "$p4d" "$tmp/pick.hdf5" "$tmp/pickz.hdf5"
expect_bad_input "robomimic z-buffer without its clip planes: refused, naming them" \
  "expected metric depth, or --robomimic-znear-m and --robomimic-zfar-m" "$tmp/rzbad" -- \
  annotate "$tmp/pickz.hdf5#demo_0" -o "$tmp/rzbad"
expect_bad_input "robomimic file without a demo named" "expected FILE.hdf5#demo_N" "$tmp/rzbad" -- \
  annotate "$tmp/pick.hdf5" -o "$tmp/rzbad"
must "$p4d" batch "$tmp/pick.hdf5" -o "$tmp/rout" --jobs 2 --annotate-options "$tmp/robo.ini" >/dev/null 2>&1
check "batch over a robomimic file: both demos done, gathered into pick/tracks.h5 as data/demo_0, data/demo_1" \
  bash -c 'python3 -c "
import json, sys
i = json.load(open(sys.argv[1]))
assert [e[\"key\"] for e in i[\"entries\"]] == [\"pick/demo_0\", \"pick/demo_1\"] and i[\"done\"] == 2, i
assert i[\"files\"] == [{\"key\": \"pick\", \"input\": sys.argv[2], \"demos\": 2, \"done\": 2, \"tracks\": \"pick/tracks.h5\"}], i[\"files\"]
" "$1/rout/index.json" "$1/pick.hdf5" && for d in demo_0 demo_1; do
    same_tracks "$1/rout/pick/tracks.h5" "$1/rfolder/tracks.h5" data/$d || exit 1; done' _ "$tmp"
must "$p4d" windows "$tmp/rout/index.json" -o "$tmp/rw.h5" >"$tmp/rw.out" 2>&1
check "p4d windows on the robomimic batch: 120 windows, actions from the demos' actions datasets" \
  grep -q "120 windows" "$tmp/rw.out"
check "python: PointTrackJoin adds the point windows to a LeRobot-style dataset by (episode_index, frame_index)" \
  env PYTHONPATH="$root/python" "$python" - "$tmp/rout/index.json" "$tmp/rw.h5" "$tmp/rout/pick/tracks.h5" <<'PY'
import sys, h5py, numpy as np, torch
from p4d_tracks import PointTrackJoin


class FakeLeRobot(torch.utils.data.Dataset):  # items as LeRobotDataset yields them, frames shuffled
    def __init__(self):
        self.rows = [(e, f) for e in (1, 0) for f in range(59, -1, -1)]
    def __len__(self):
        return len(self.rows)
    def __getitem__(self, i):
        e, f = self.rows[i]
        return {"episode_index": torch.tensor(e), "frame_index": torch.tensor(f), "observation.state": torch.zeros(6)}


windows = h5py.File(sys.argv[2])
for tracks in (sys.argv[1], {e: (sys.argv[3], f"data/demo_{e}") for e in (0, 1)}):
    joined = PointTrackJoin(FakeLeRobot(), tracks)
    assert len(joined) == 120
    for i in range(0, 120, 7):
        item = joined[i]
        e, f = int(item["episode_index"]), int(item["frame_index"])
        w = e * 60 + f  # p4d windows: episode-major, then frame
        for k in ("points", "targets", "target_mask"):
            assert np.array_equal(item["track_" + k].numpy(), windows[k][w]), (k, e, f)
        assert item["observation.state"].shape == (6,)
try:
    PointTrackJoin(FakeLeRobot(), {0: sys.argv[1]})[0]
    raise AssertionError("episode 1 has no tracks: expected KeyError")
except KeyError as error:
    assert "episode 1" in str(error)
PY

section replay
# Simulation ground truth by replay: the pick sample as a robomimic demo with its model (model_file) and states,
# twice; p4d batch --mode replay runs p4d simulate tracks on each demo.
make_file=$(dirname "$p4d")/../tests/make_robomimic_file
must "$make_file" samples/tabletop_pick "$tmp/sim.hdf5" demo_0 metric --model samples/scenes/tabletop_pick.xml
must "$python" -c "import h5py, sys; f = h5py.File(sys.argv[1], 'a'); f.copy('data/demo_0', 'data/demo_1')" "$tmp/sim.hdf5"
printf '[simulate.tracks]\nasset-roots = %s/samples/scenes\nnum-points = 256\nrobot-root-body = robot_base\n' "$root" \
  >"$tmp/replay.ini"
printf '[simulate.render]\nasset-roots = %s/samples/scenes\nrobot-root-body = robot_base\n' "$root" >>"$tmp/replay.ini"
must "$p4d" batch "$tmp/sim.hdf5" -o "$tmp/rpout" --mode replay --simulate-options "$tmp/replay.ini" --jobs 2 \
  >/dev/null 2>&1
must "$p4d" simulate tracks samples/scenes/tabletop_pick.xml samples/tabletop_pick/states.csv \
  --options "$tmp/replay.ini" -o "$tmp/rpdirect.h5" >/dev/null 2>&1
check "batch --mode replay: both demos' ground truth (60 frames, 256 points), equal to simulate tracks on the sample" \
  "$python" - "$tmp/rpout/index.json" "$tmp/rpout/sim/tracks.h5" "$tmp/rpdirect.h5" <<'PY'
import json, sys, h5py, numpy as np
i = json.load(open(sys.argv[1]))
assert i["done"] == 2 and all(e["frames"] == 60 and e["points"] == 256 for e in i["entries"]), i
gathered, direct = h5py.File(sys.argv[2]), h5py.File(sys.argv[3])
for demo in ("demo_0", "demo_1"):
    for k in ("points", "visible", "label"):
        assert np.array_equal(gathered["data/" + demo][k][()], direct[k][()]), (demo, k)
PY
expect_bad_input "batch --mode replay over episode folders: refused (replay needs a model and states)" \
  "expected a demo of an HDF5 file" "$tmp/rpbad" -- batch samples -o "$tmp/rpbad" --mode replay
# LIBERO's layout (images bottom-up, no depth, no camera_info): each demo rendered from its states at the images'
# cameras and resolution (p4d simulate render), then annotated.
must "$make_file" samples/tabletop_pick "$tmp/libero.hdf5" demo_0 libero --model samples/scenes/tabletop_pick.xml
printf '[annotate]\noverlay-num-stills = 0\nnum-points = 128\nmasks = segment\n' >"$tmp/libero.ini"
must "$p4d" batch "$tmp/libero.hdf5" -o "$tmp/lbout" --annotate-options "$tmp/libero.ini" \
  --simulate-options "$tmp/replay.ini" >/dev/null 2>&1
check "batch over a LIBERO-layout file: the demo rendered at its cameras (front, left, right) and 320x240, the sample's depth exactly, then annotated" \
  bash -c 'for c in front left right; do
    same_pixels "samples/tabletop_pick/$c/depth/000030.png" \
    "$1/lbout/libero/demo_0/episode/$c/depth/000030.png" || { echo "$c depth differs"; exit 1; }; done &&
    python3 -c "
import json, sys
e = json.load(open(sys.argv[1]))[\"entries\"][0]
assert e[\"status\"] == \"done\" and e[\"frames\"] == 60 and e[\"episode\"].endswith(\"libero/demo_0/episode\"), e
assert e[\"source\"].endswith(\"libero.hdf5#demo_0\"), e
" "$1/lbout/index.json"' _ "$tmp"
must "$p4d" windows "$tmp/lbout/index.json" -o "$tmp/lbw.h5" >"$tmp/lbw.out" 2>&1
check "p4d windows on the LIBERO batch index: the rendered episode's 60 windows" grep -q " 60 windows" "$tmp/lbw.out"

# ---- p4d bench batch on a small dataset: the wall and CPU times, the scaling and the memory figures it reports ----
section bench
must "$p4d" bench batch --scene samples/synthetic_tabletop --entries 2 --short-frames 12 --long-frames 36 \
  --json "$tmp/bench_batch.json" >"$tmp/bench_batch.out" 2>&1
check "bench batch: wall and CPU times of 1 and 2 workers against the decode floor, memory growth beside the ratio" \
  "$python" - "$tmp/bench_batch.json" "$(nproc)" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))
cores = int(sys.argv[2])
print({k: round(v, 2) if isinstance(v, float) else v for k, v in b.items()})
assert b["entries"] == 2 and b["decode_s"] > 0 and b["one_worker_s"] > b["decode_s"], b
# Three rounds of floor, 1 worker, 2 workers; each figure the median over the rounds, each ratio within its round.
rounds = b["rounds"]
assert len(rounds) == 3, b
median = lambda values: sorted(values)[len(values) // 2]
for key in ("decode_s", "one_worker_s", "two_workers_s", "one_worker_cpu_s", "two_workers_cpu_s"):
    assert b[key] == median([r[key] for r in rounds]), key
assert b["ratio"] == median([r["one_worker_s"] / r["decode_s"] for r in rounds]), b
assert b["cpu_ratio"] == median([r["one_worker_cpu_s"] / r["decode_s"] for r in rounds]), b
assert b["scaling"] == median([r["one_worker_s"] / r["two_workers_s"] for r in rounds]), b
# CPU time: the batch and its workers (p4d's own start and the entries), at most every core busy the whole time.
for r in rounds:
    for run in ("one_worker", "two_workers"):
        assert 0.3 * r[run + "_s"] < r[run + "_cpu_s"] < (cores + 0.5) * r[run + "_s"], (run, r)
short, long = b["peak_memory_mb"]
assert 20 < short and 20 < long, b
assert abs(b["memory_growth_mb"] - (long - short)) < 1e-9 and abs(b["memory_ratio"] - long / short) < 1e-9, b
PY
check "bench batch prints the CPU lines and the growth" grep -q "1 worker CPU .* cores busy .*growth" \
  <(tr '\n' ' ' <"$tmp/bench_batch.out")

finish
