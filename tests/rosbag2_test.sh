#!/usr/bin/env bash
# p4d import rosbag on ROS 2 recordings (issue 29): rosbag2 folders the test writes with the messages of the ROS 1
# bags of tests/make_bag.py (tests/make_bag2.py: MCAP uncompressed, zstd and lz4 chunks, without summary, per-message
# and per-file zstd, sqlite3 with and without the schema table, big-endian CDR, type names without /msg/, splits,
# realsense-ros 4.x names). Each import must equal the import of the ROS 1 bag file for file (the same frames,
# byte for byte). An MCAP writer and reader P4D did not write (tests/mcap_check: @mcap/core,
# @foxglove/rosmsg2-serialization) cross-check both ways; real Kinect frames from ../shared/data/tum_fr3_teddy_part.
# Usage: tests/rosbag2_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
cd "$root"
make_bag() { "$python" "$root/tests/make_bag.py" "$@"; }
make_bag2() { "$python" "$root/tests/make_bag2.py" "$@"; }
raw=$(dirname "$p4d")/../tests/make_raw_recording
modules=$(dirname "$p4d")/../tests/mcap_check/node_modules
tum=../shared/data/tum_fr3_teddy_part
import() { "$p4d" import rosbag "$@" >/dev/null 2>"$tmp/import.err"; }
# same_episode A B: every file of two imports equal byte for byte (the summaries and markers name the inputs).
same_episode() { diff -r -q -x import.summary.json -x .p4d_import "$1" "$2"; }
field() {  # field JSON EXPRESSION: prints the Python expression over the summary `s`
  "$python" -c "import json, sys; s = json.load(open(sys.argv[1])); print(($2))" "$1" 2>/dev/null
}
# node_check ARGS...: tests/mcap_check/check.cjs with its pinned packages (npm ci at build time).
node_check() { NODE_PATH="$modules" timeout 300 node "$root/tests/mcap_check/check.cjs" "$@"; }
# same_digests EXPECTED.json GOT.json: the decoded messages (tests/mcap_check digests) equal, in time order.
same_digests() {
  "$python" - "$1" "$2" <<'PY'
import json, sys
def load(path):
    rows = [json.loads(l) for l in open(path) if l.strip()]
    return sorted(rows, key=lambda r: (int(r["time"]), r["topic"]))
a, b = load(sys.argv[1]), load(sys.argv[2])
assert len(a) == len(b) and len(a) > 0, (len(a), len(b))
for x, y in zip(a, b):
    assert x == y, (x, y)
PY
}

# ---- MCAP: the same frames as the ROS 1 bag, in every chunk compression, with and without summary ----
section mcap
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag"
  must import "$tmp/a.bag" -o "$tmp/ros1"
  for kind in plain zstd lz4 nosummary; do
    case $kind in
      plain) opts=() ;; zstd) opts=(--compression zstd) ;; lz4) opts=(--compression lz4 --chunk-bytes 300000) ;;
      nosummary) opts=(--compression zstd --no-summary) ;;
    esac
    must make_bag2 "$tmp/a.bag" "$tmp/mcap_$kind" "${opts[@]}"
    must import "$tmp/mcap_$kind" -o "$tmp/out_$kind"
  done
fi
for kind in plain zstd lz4 nosummary; do
  check "mcap $kind: the import equals the ROS 1 bag's file for file (rig, timestamps, every PNG)" \
    same_episode "$tmp/ros1" "$tmp/out_$kind"
done
check "mcap: the summary says rosbag2 mcap, 12 frames, the realsense-ros layout, aligned depth" bash -c '
  test "$("$0" -c "import json; s = json.load(open(\"$1\")); print(s[\"storage\"], s[\"frames\"], s[\"layout\"], s[\"cameras\"][0][\"registration\"])")" = "rosbag2 mcap 12 realsense-ros aligned (/cam0/aligned_depth_to_color/image_raw)"' \
  "$python" "$tmp/out_plain/import.summary.json"

# ---- sqlite3 .db3: Humble+ (schema table) and Foxy (none), big-endian CDR, type names without /msg/, splits ----
section db3
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag" --colour bgr
  must import "$tmp/a.bag" -o "$tmp/ros1"
  must make_bag2 "$tmp/a.bag" "$tmp/db3_new" --storage sqlite3
  must make_bag2 "$tmp/a.bag" "$tmp/db3_old" --storage sqlite3 --no-schema-table --short-types
  must make_bag2 "$tmp/a.bag" "$tmp/db3_be" --storage sqlite3 --big-endian --splits 3
  must make_bag2 "$tmp/a.bag" "$tmp/mcap_be" --big-endian --short-types --splits 2 --compression zstd
  for kind in db3_new db3_old db3_be mcap_be; do must import "$tmp/$kind" -o "$tmp/out_$kind"; done
fi
check ".db3 with the schema table: equals the ROS 1 import" same_episode "$tmp/ros1" "$tmp/out_db3_new"
check ".db3 without the schema table, types without /msg/: equals the ROS 1 import" \
  same_episode "$tmp/ros1" "$tmp/out_db3_old"
check ".db3 in 3 splits, big-endian CDR: equals the ROS 1 import" same_episode "$tmp/ros1" "$tmp/out_db3_be"
check "mcap in 2 splits, big-endian CDR, types without /msg/: equals the ROS 1 import" \
  same_episode "$tmp/ros1" "$tmp/out_mcap_be"
check ".db3 in 3 splits: the summary lists the 3 files read" \
  test "$(field "$tmp/out_db3_be/import.summary.json" 'len(s["files"]), s["storage"]')" = "(3, 'rosbag2 sqlite3')"

# ---- realsense-ros 4.x names, JPEG + compressedDepth, 3 cameras, joint states; per-message and per-file zstd;
#      unaligned depth registered with /tf_static ----
section realsense4
if in_section; then
  make_bag samples/tabletop_pick "$tmp/c.bag" --colour jpeg --depth cd16
  must import "$tmp/c.bag" -o "$tmp/ros1"
  must make_bag2 "$tmp/c.bag" "$tmp/msg" --realsense4 --mode MESSAGE
  must make_bag2 "$tmp/c.bag" "$tmp/file" --realsense4 --mode FILE --storage sqlite3
  must import "$tmp/msg" -o "$tmp/out_msg"
  must import "$tmp/file" -o "$tmp/out_file"
  must "$p4d" import rosbag2 "$tmp/msg" -o "$tmp/out_left" \
    --topics left=/left/left/color/image_raw/compressed,/left/left/aligned_depth_to_color/image_raw/compressedDepth
  must "$p4d" import rosbag "$tmp/c.bag" -o "$tmp/ros1_left" \
    --topics left=/left/color/image_raw/compressed,/left/aligned_depth_to_color/image_raw/compressedDepth
  make_bag samples/synthetic_tabletop "$tmp/u.bag" --cameras 1 --unaligned 0.05 --depth cd32 --colour png
  must import "$tmp/u.bag" -o "$tmp/ros1_u"
  must make_bag2 "$tmp/u.bag" "$tmp/u" --realsense4 --compression lz4
  must import "$tmp/u" -o "$tmp/out_u"
fi
check "realsense-ros 4.x, per-message zstd: equals the ROS 1 import (3 cameras, JPEG and PNG kept, proprio.csv)" \
  same_episode "$tmp/ros1" "$tmp/out_msg"
check "realsense-ros 4.x, per-file zstd .db3: equals the ROS 1 import" same_episode "$tmp/ros1" "$tmp/out_file"
check "realsense-ros 4.x: the cameras are named after the namespace (/left/left -> left), topics as recorded" \
  test "$(field "$tmp/out_msg/import.summary.json" '[c["name"] for c in s["cameras"]], s["cameras"][0]["color_topic"], s["joint_state_messages"] > 0')" \
  = "(['front', 'left', 'right'], '/front/front/color/image_raw/compressed', True)"
check "import rosbag2 --topics: one camera, equal to the ROS 1 import of the same --topics" \
  same_episode "$tmp/ros1_left" "$tmp/out_left"
check "unaligned 32FC1 compressedDepth reprojected with /tf_static: equals the ROS 1 import" \
  same_episode "$tmp/ros1_u" "$tmp/out_u"

# ---- the recording as an episode (no import): info, lift ----
section episode
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag"
  must import "$tmp/a.bag" -o "$tmp/ros1"
  must make_bag2 "$tmp/a.bag" "$tmp/rec" --compression zstd
  mkdir -p "$tmp/single"
  must make_bag2 "$tmp/a.bag" "$tmp/single/take.db3" --storage sqlite3 --single
  must "$p4d" lift "$tmp/ros1" --frame 3 -o "$tmp/ros1.ply"
  must "$p4d" lift "$tmp/rec" --frame 3 -o "$tmp/rec.ply"
  must "$p4d" lift "$tmp/single/take.db3" --frame 3 -o "$tmp/single.ply"
fi
check "a rosbag2 folder as an episode: p4d info reads 12 frames of 2 cameras, layout rosbag2" \
  bash -c '"$0" info "$1" >"$2" && grep -q "12 frames" "$2" && grep -q rosbag2 "$2"' "$p4d" "$tmp/rec" "$tmp/info.txt"
check "a rosbag2 folder as an episode: lift frame 3 gives the cloud of the imported ROS 1 bag, byte for byte" \
  cmp "$tmp/ros1.ply" "$tmp/rec.ply"
check "a single .db3 file as an episode: the same cloud" cmp "$tmp/ros1.ply" "$tmp/single.ply"

# ---- resume and reruns ----
section resume
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag" --cameras 1
  must make_bag2 "$tmp/a.bag" "$tmp/rec" --storage sqlite3
  must import "$tmp/rec" -o "$tmp/once"
  must import "$tmp/rec" -o "$tmp/twice"
  must import "$tmp/rec" -o "$tmp/cut"
  rm -f "$tmp"/cut/cam0/rgb/00000[5-9].png "$tmp"/cut/cam0/depth/0000[1][01].png "$tmp/cut/rig.yaml"
  must import "$tmp/rec" -o "$tmp/cut"
fi
check "two imports of one ROS 2 recording are byte-identical" same_episode "$tmp/once" "$tmp/twice"
check "an interrupted import resumes: 5 frames kept, the rest written, equal to a whole import" bash -c '
  test "$("$0" -c "import json; print(json.load(open(\"$1/import.summary.json\"))[\"frames_kept\"])")" = 5 &&
  diff -r -q -x import.summary.json "$1" "$2"' "$python" "$tmp/cut" "$tmp/once"

# ---- split recordings: a missing split named, or skipped with a count when asked ----
section splits
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag" --cameras 1
  must make_bag2 "$tmp/a.bag" "$tmp/rec" --splits 3
  rm "$tmp/rec/rec_2.mcap"
  must import "$tmp/rec" -o "$tmp/some" --skip-missing-splits
fi
expect_bad_input "a missing split is named" "rec/metadata.yaml: relative_file_paths: expected every split it lists" \
  "$tmp/none" -- import rosbag "$tmp/rec" -o "$tmp/none"
check "--skip-missing-splits: the frames of the splits there, the missing one listed in the summary" \
  test "$(field "$tmp/some/import.summary.json" '0 < s["frames"] < 12, [p.split("/")[-1] for p in s["missing_splits"]]')" \
  = "(True, ['rec_2.mcap'])"

# ---- a recording cut short (no footer, the last chunk cut): its complete chunks are read ----
section cut_short
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/a.bag" --cameras 1
  must make_bag2 "$tmp/a.bag" "$tmp/rec" --compression zstd --chunk-bytes 200000
  "$python" -c "import sys; p = sys.argv[1]; d = open(p, 'rb').read(); open(p, 'wb').write(d[:len(d) * 2 // 3])" \
    "$tmp/rec/rec_0.mcap"
  must import "$tmp/rec" -o "$tmp/out"
fi
check "a recording cut short: the frames of its complete chunks, the bytes lost counted" \
  test "$(field "$tmp/out/import.summary.json" '4 <= s["frames"] < 12, s["cut_short_bytes"] > 0')" = "(True, True)"

# ---- p4d info on a bag that is no episode: what it holds, why it is no episode, exit 2 ----
section info
if in_section; then
  make_bag samples/tabletop_pick "$tmp/j.bag" --cameras 1 --omit /front/aligned_depth_to_color/image_raw
  must make_bag2 "$tmp/j.bag" "$tmp/rec" --storage sqlite3
  "$p4d" info "$tmp/rec" >"$tmp/info2.txt" 2>"$tmp/info2.err"
  echo $? >"$tmp/info2.rc"
  "$p4d" info "$tmp/j.bag" >"$tmp/info1.txt" 2>"$tmp/info1.err"
  echo $? >"$tmp/info1.rc"
fi
check "info on a ROS 2 recording without depth: exit 2, storage, topics with types and counts, time span, why" bash -c '
  test "$(cat "$0.rc")" = 2 && grep -q "storage: rosbag2 sqlite3" "$0.txt" &&
  grep -q "/front/color/image_raw | sensor_msgs/msg/Image | 60 messages" "$0.txt" &&
  grep -q "/joint_states | sensor_msgs/msg/JointState | 60 messages" "$0.txt" && grep -q "^time: 1700000000" "$0.txt" &&
  grep -q "^not an episode: .*realsense-ros or RealSense Viewer topics" "$0.txt" && grep -q "p4d: error:" "$0.err"' \
  "$tmp/info2"
check "info on a ROS 1 bag without depth: the same listing (storage ROS 1 bag), exit 2" bash -c '
  test "$(cat "$0.rc")" = 2 && grep -q "storage: ROS 1 bag" "$0.txt" &&
  grep -q "/front/color/image_raw | sensor_msgs/Image | 60 messages" "$0.txt" && grep -q "^not an episode:" "$0.txt"' \
  "$tmp/info1"

# ---- the cross-check with Foxglove's MCAP and CDR libraries, both ways ----
section npm
have_node=false
if in_section; then
  if [ -d "$modules/@mcap/core" ] && command -v node >/dev/null; then have_node=true; fi
fi
if $have_node; then
  make_bag samples/tabletop_pick "$tmp/c.bag" --cameras 2 --colour jpeg --depth cd16
  make_bag samples/synthetic_tabletop "$tmp/a.bag" --cameras 1
  for bag in a c; do
    must import "$tmp/$bag.bag" -o "$tmp/ros1_$bag"
    must make_bag2 "$tmp/$bag.bag" "$tmp/$bag.json" --json
    must make_bag2 "$tmp/$bag.bag" "$tmp/$bag.digest" --digest
    must node_check write "$tmp/$bag.json" "$tmp/node_$bag.mcap" zstd
    must node_check write "$tmp/$bag.json" "$tmp/node_plain_$bag.mcap"
    must import "$tmp/node_$bag.mcap" -o "$tmp/from_node_$bag"
    must import "$tmp/node_plain_$bag.mcap" -o "$tmp/from_node_plain_$bag"
  done
  for kind in plain zstd lz4; do
    opts=(); [ $kind = plain ] || opts=(--compression $kind)
    must make_bag2 "$tmp/c.bag" "$tmp/p4d_$kind" "${opts[@]}"
    node_check read "$tmp/p4d_$kind/p4d_${kind}_0.mcap" >"$tmp/read_$kind.json"
  done
  must make_bag2 "$tmp/c.bag" "$tmp/p4d_be" --big-endian
  node_check read "$tmp/p4d_be/p4d_be_0.mcap" >"$tmp/read_be.json"
  must "$raw" samples/synthetic_tabletop 12 "$tmp/cpp.mcap" zstd
  node_check read "$tmp/cpp.mcap" >"$tmp/read_cpp.json"
  for bag in a c; do
    check "Foxglove's writer ($bag, zstd chunks): P4D's import equals the ROS 1 bag's" \
      same_episode "$tmp/ros1_$bag" "$tmp/from_node_$bag"
    check "Foxglove's writer ($bag, uncompressed): P4D's import equals the ROS 1 bag's" \
      same_episode "$tmp/ros1_$bag" "$tmp/from_node_plain_$bag"
  done
  for kind in plain zstd lz4 be; do
    check "Foxglove's reader on make_bag2's MCAP ($kind; CRCs checked): every message decodes to the bag's values" \
      same_digests "$tmp/c.digest" "$tmp/read_$kind.json"
  done
  check "Foxglove's reader on P4D's C++ MCAP writer (zstd): 2 camera_infos and 12 frames, 640x480... as written" \
    "$python" - "$tmp/read_cpp.json" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
kinds = sorted({(r["topic"], r.get("encoding")) for r in rows})
assert len(rows) == 2 + 24, len(rows)
assert kinds == [("/cam0/aligned_depth_to_color/camera_info", None), ("/cam0/aligned_depth_to_color/image_raw", "32FC1"),
                 ("/cam0/color/camera_info", None), ("/cam0/color/image_raw", "rgb8")], kinds
assert rows[0]["stamp"] == "1700000000.000000000", rows[0]
PY
else
  skip_unavailable "the npm cross-check" "the pinned packages of tests/mcap_check are not installed (npm ci failed)"
fi

# ---- real Kinect frames (../shared/data/tum_fr3_teddy_part): ROS 1 bag, C++ MCAP, make_bag2 .db3 ----
section tum
if [ -d "$tum" ]; then
  if in_section; then
    must "$raw" "$tum" 20 "$tmp/t.bag"
    must "$raw" "$tum" 20 "$tmp/t.mcap" zstd
    must make_bag2 "$tmp/t.bag" "$tmp/tdb" --storage sqlite3 --big-endian
    must import "$tmp/t.bag" -o "$tmp/ros1"
    must import "$tmp/t.mcap" -o "$tmp/mcap"
    must import "$tmp/tdb" -o "$tmp/db3"
  fi
  check "real frames: the C++ MCAP writer's recording imports equal to the ROS 1 bag's (20 frames, 640x480)" \
    same_episode "$tmp/ros1" "$tmp/mcap"
  check "real frames: a big-endian .db3 of the bag's messages imports equal to the ROS 1 bag's" \
    same_episode "$tmp/ros1" "$tmp/db3"
  check "real frames: 20 frames of 640x480" test "$(field "$tmp/mcap/import.summary.json" 's["frames"]')" = 20
else
  skip "real Kinect frames as ROS 2 recordings" "$tum is absent"
fi

# ---- corrupted recordings never crash: each imports or is refused (exit 2, one message) ----
section corrupted
if in_section; then
  make_bag samples/synthetic_tabletop "$tmp/g.bag" --cameras 1
  must make_bag2 "$tmp/g.bag" "$tmp/g" --compression zstd --chunk-bytes 200000
  must make_bag2 "$tmp/g.bag" "$tmp/gl" --compression lz4 --chunk-bytes 200000 --no-summary
fi
check "30 corrupted MCAP files (bytes changed or cut, seed 29): each imports (exit 0) or is refused (exit 2)" \
  "$python" - "$tmp/g/g_0.mcap" "$tmp/gl/gl_0.mcap" "$p4d" "$tmp/mutated" <<'PY'
import random, subprocess, sys
sources, p4d, work = [open(p, "rb").read() for p in sys.argv[1:3]], sys.argv[3], sys.argv[4]
rng = random.Random(29)
for i in range(30):
    b = bytearray(sources[i % 2])
    if i % 3 == 2:
        b = b[:rng.randrange(len(b))]
    else:
        for _ in range(rng.randint(1, 20)):
            b[rng.randrange(4096 if i % 3 == 1 else len(b))] = rng.randrange(256)
    open(work + ".mcap", "wb").write(b)
    subprocess.run(["rm", "-rf", work])
    r = subprocess.run([p4d, "import", "rosbag", work + ".mcap", "-o", work], capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 2), (i, r.returncode, r.stderr[-400:])
    if r.returncode == 2:
        assert r.stderr.count("p4d: error: ") == 1, (i, r.stderr[-400:])
PY

finish
