#!/usr/bin/env bash
# p4d batch through a real single-node Slurm cluster that the test starts and stops itself (tests/slurm_cluster.sh):
# 8 episodes as a 4-task job array and a merge job give outputs byte-identical to a local run, a failing entry shows
# in the merged index, and a cancelled task resubmitted does only its remainder.
# Usage: tests/slurm_test.sh PATH_TO_P4D
set -uo pipefail
p4d=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")  # absolute: the job scripts run it from anywhere
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
source "$root/tests/lib.sh"
source "$root/tests/slurm_cluster.sh"
trap 'slurm_stop; rm -rf "$tmp"' EXIT
python=/usr/bin/python3

printf '[annotate]\noverlay-num-stills = 0\nnum-points = 128\n' >"$tmp/annotate.ini"
# Eight entries: copies of a 40-frame synthetic episode (about a second each), ep_3 with a depth image missing. Every
# section needs them and the cluster: made outside `must` (which runs only inside a selected section).
"$p4d" synth "$tmp/proto" --num-frames 40 >/dev/null 2>&1 || fail "p4d synth failed"
mkdir -p "$tmp/data"
for i in $(seq 0 7); do cp -r "$tmp/proto" "$tmp/data/ep_$i"; done
rm "$tmp/data/ep_3/cam0/depth/000005.png"
slurm_start || fail "the single-node Slurm cluster did not start (tests/slurm_cluster.sh; logs in $slurm_dir/log)"
export -f slurm_states  # for the checks run by bash -c

# The merged index: 7 entries done, ep_3 failed with annotate's error, `pending` of them left.
check_index() {
  "$python" - "$1" "$2" <<'PY'
import json, sys
i = json.load(open(sys.argv[1]))
e = {x["key"]: x for x in i["entries"]}
pending = int(sys.argv[2])
assert (i["done"], i["failed"], i["pending"]) == (7 - pending, 1, pending), {k: v["status"] for k, v in e.items()}
assert e["ep_3"]["status"] == "failed" and "ep_3/cam0/depth" in e["ep_3"]["error"], e["ep_3"]
assert all(e[k]["frames"] == 40 and e[k]["points"] == 128 and e[k]["peak_memory_mb"] > 0
           for k in e if e[k]["status"] == "done"), e
PY
}

section array
rc=0
if in_section; then
  "$p4d" batch "$tmp/data" -o "$tmp/out" --jobs 2 --annotate-options "$tmp/annotate.ini" >/dev/null 2>&1
  rc=$?
  mv "$tmp/out" "$tmp/ref"
fi
check "local reference run: exit 3 (ep_3 failed)" test "$rc" -eq 3
must "$p4d" batch "$tmp/data" -o "$tmp/out" --slurm --slurm-shards 4 --annotate-options "$tmp/annotate.ini" \
  >"$tmp/ids" 2>/dev/null
read -r array_id merge_id <"$tmp/ids" 2>/dev/null
must slurm_wait "${merge_id:-none}" 120
check "slurm: 4 array tasks, shard 3 (ep_3, ep_7) FAILED, the others COMPLETED; merge ran after them" \
  bash -c 'test "$(echo $(slurm_states "$1"))" = "0 COMPLETED 1 COMPLETED 2 COMPLETED 3 FAILED" &&
    slurm_states "$2" | grep -qE "^- (COMPLETED|FAILED)$"' _ "${array_id:-none}" "${merge_id:-none}"
check "slurm merged index: 7 done, ep_3 failed with its one-line error" check_index "$tmp/out/index.json" 0
check "slurm outputs byte-identical to the local run (tracks.h5, tracks.ply, summary.json of all 7)" \
  bash -c 'for i in 0 1 2 4 5 6 7; do for f in tracks.h5 tracks.ply summary.json; do
    cmp -s "$1/ref/ep_$i/$f" "$1/out/ep_$i/$f" || { echo "ep_$i/$f differs"; exit 1; }; done; done' _ "$tmp"

section cancel
# Task 1 (ep_1, ep_5) cancelled after its first entry; resubmitted alone, it does ep_5 only.
must "$p4d" batch "$tmp/data" -o "$tmp/cout" --slurm --slurm-shards 4 --annotate-options "$tmp/annotate.ini" \
  >"$tmp/cids" 2>/dev/null
read -r array_id merge_id <"$tmp/cids" 2>/dev/null
if in_section; then
  for _ in $(seq 600); do [ -f "$tmp/cout/logs/ep_1.json" ] && break; sleep 0.05; done
  scancel "${array_id}_1"
fi
must slurm_wait "${merge_id:-none}" 120
check "slurm: task 1 CANCELLED after ep_1; the merged index has ep_5 pending" \
  bash -c 'slurm_states "$1" | grep -qx "1 CANCELLED" && "$2" -c "
import json, sys
e = {x[\"key\"]: x[\"status\"] for x in json.load(open(sys.argv[1]))[\"entries\"]}
assert e[\"ep_1\"] == \"done\" and e[\"ep_5\"] == \"pending\", e" "$3/cout/index.json"' _ "${array_id:-none}" "$python" "$tmp"
stamp=$(stat -c %Y "$tmp/cout/ep_1/tracks.h5" 2>/dev/null)
resubmitted=""
if in_section; then
  resubmitted=$(sbatch --parsable --array=1 "$tmp/cout/slurm/array.sh")
  merge_again=$(sbatch --parsable --dependency="afterany:$resubmitted" "$tmp/cout/slurm/merge.sh")
  slurm_wait "$merge_again" 120
fi
check "slurm: task 1 resubmitted (sbatch --array=1 OUT/slurm/array.sh) ran ep_5 only, ep_1 kept as it was" \
  bash -c 'log="$1/cout/logs/slurm-${2}_1.out"; grep -q "\] ep_5 done" "$log" && ! grep -q "\] ep_1 " "$log" &&
    test "$(stat -c %Y "$1/cout/ep_1/tracks.h5")" = "$3"' _ "$tmp" "$resubmitted" "$stamp"
check "slurm merged index after the resubmission: 7 done, ep_3 failed, none pending" check_index "$tmp/cout/index.json" 0

finish
