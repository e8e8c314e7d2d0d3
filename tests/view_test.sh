#!/usr/bin/env bash
# The offline viewer page (p4d view, annotate's view.html) in a real browser: Debian's chromium, headless, software
# WebGL (SwiftShader). The page is one file with nothing fetched; it loads with no uncaught error and says it is
# ready; its canvas draws (pixels off the background); another frame (the URL hash, as the slider sets it) changes
# the picture; a screenshot matches the committed reference (tests/reference/view_pick_30.png) within a tolerance;
# moving cameras move; a broken page is caught (the check can fail).
# Usage: tests/view_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"
compare=$(dirname "$p4d")/../tests/image_compare
browser=$(command -v chromium || true)

# shoot PAGE FRAME PNG: a 800x500 screenshot of the page at FRAME, paused; the browser's log in PNG.log.
shoot() {
  timeout 120 "$browser" --headless --no-sandbox --use-gl=swiftshader --enable-unsafe-swiftshader \
    --window-size=800,500 --virtual-time-budget=8000 --enable-logging=stderr --v=0 --screenshot="$3" \
    "file://$1#frame=$2&play=0" >/dev/null 2>"$3.log"
}
# dom PAGE FRAME: the page's DOM once loaded.
dom() {
  timeout 120 "$browser" --headless --no-sandbox --use-gl=swiftshader --enable-unsafe-swiftshader \
    --window-size=800,500 --virtual-time-budget=8000 --dump-dom "file://$1#frame=$2&play=0" 2>/dev/null
}
no_page_errors() { ! grep -h -E "Uncaught|:ERROR:CONSOLE" "$@"; }
stat_of() { [ -f "$1" ] || return 0; "$compare" "$@" 2>/dev/null | tr '\n' ' '; }  # empty outside its section
stat_of_png() { stat_of "$@"; }
export -f no_page_errors stat_of stat_of_png
export compare

section page
must test -n "$browser"
must "$p4d" view samples/tabletop_pick samples/tabletop_pick/gt_tracks.h5 -o "$tmp/pick.html" >/dev/null 2>&1
if in_section; then
  shoot "$tmp/pick.html" 0 "$tmp/pick_0.png"
  shoot "$tmp/pick.html" 30 "$tmp/pick_30.png"
  dom "$tmp/pick.html" 30 >"$tmp/pick_30.dom"
fi
check "view: one self-contained file (no script or link fetched), under 8 MB, sizes per part in the summary" \
  "$python" - "$tmp/pick.html" "$tmp/pick.summary.json" <<'PY'
import json, re, sys
html = open(sys.argv[1]).read()
assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html), "the page fetches something"
s = json.load(open(sys.argv[2]))
assert s["bytes"] < 8e6 and s["frames"] == 60 and s["cameras"] == 3 and s["tracks_drawn"] == [1000], s
assert set(s["part_bytes"]) == {"cameras", "cloud", "tracks tracks", "viewer script"}, s["part_bytes"]
PY
check "view: the page's camera frames the robot's and the objects' tracks first, the whole scene a click away" \
  "$python" - "$tmp/pick.html" samples/tabletop_pick/gt_tracks.h5 <<'PY'
import h5py, json, re, sys
import numpy as np
meta = json.loads(re.search(r'<script id="p4d-meta" type="application/json">(.*?)</script>', open(sys.argv[1]).read(),
                            re.S).group(1))
f = h5py.File(sys.argv[2], "r")
points, label = f["points"][:], f["label"][:]
drawn = points[:, [i * points.shape[1] // 1000 for i in range(1000)]]
action = drawn[:, np.isin(label[[i * points.shape[1] // 1000 for i in range(1000)]], (2, 3))].reshape(-1, 3)
assert np.allclose(meta["focus"]["min"], action.min(0), atol=1e-5) and np.allclose(meta["focus"]["max"], action.max(0), atol=1e-5), meta["focus"]
assert np.allclose(meta["scene_focus"]["min"], drawn.reshape(-1, 3).min(0), atol=1e-5), meta["scene_focus"]
assert all(s > a for s, a in zip(np.ptp(drawn.reshape(-1, 3), 0), np.ptp(action, 0))), "the action is the smaller box"
PY
check "view loads in headless chromium with no uncaught error, and is ready at frame 30" \
  bash -c 'no_page_errors "$1.log" "$2.log" && grep -q "data-ready=\"1\"" "$3" && grep -q "frame 30 (31/60)" "$3"' \
  _ "$tmp/pick_0.png" "$tmp/pick_30.png" "$tmp/pick_30.dom"
check "view: the canvas draws the cloud, tracks and cameras (over 5 % of pixels off the background)" \
  "$python" -c "import sys; f = float(sys.argv[1].split()[1]); assert f > 0.05, f" "$(stat_of "$tmp/pick_30.png")"
check "view: another frame (the slider's value) changes the picture (over 1 % of pixels)" \
  "$python" -c "import sys; w = sys.argv[1].split(); assert float(w[5]) > 0.01, w" \
  "$(stat_of "$tmp/pick_0.png" "$tmp/pick_30.png")"
check "view: frame 30 matches the committed reference screenshot (mean difference < 4, < 3 % of pixels changed)" \
  "$python" -c "import sys; w = sys.argv[1].split(); assert float(w[3]) < 4 and float(w[5]) < 0.03, w" \
  "$(stat_of "$tmp/pick_30.png" "$root/tests/reference/view_pick_30.png")"
# Driven like a user (puppeteer-core, installed with the viewer's npm packages): click the slider, press play.
modules=$(dirname "$p4d")/../viewer/node_modules
if in_section; then
  NODE_PATH="$modules" timeout 120 node "$root/tests/view_ui.cjs" "$tmp/pick.html" "$tmp/ui_a.png" "$tmp/ui_b.png" \
    >"$tmp/ui.json" 2>"$tmp/ui.err"
fi
check "view in puppeteer: no page or console error; a click at 60 % of the slider shows frame 35 and changes the picture; play advances" \
  "$python" - "$tmp/ui.json" "$(stat_of "$tmp/ui_a.png" "$tmp/ui_b.png")" <<'PY'
import json, sys
r = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
assert r["ready"] and not r["errors"], r
assert abs(r["clicked"] - 35) <= 1 and r["played"] != r["clicked"], r
assert float(sys.argv[2].split()[5]) > 0.01, sys.argv[2]
PY
if in_section; then
  sed 's|<script id="p4d-meta" type="application/json">{|&{|' "$tmp/pick.html" >"$tmp/broken.html"
  shoot "$tmp/broken.html" 0 "$tmp/broken.png"
fi
check "view: a broken page (bad embedded JSON) is caught by the same check" \
  bash -c '! no_page_errors "$1.log" >/dev/null' _ "$tmp/broken.png"

section long
must test -n "$browser"
# A long episode's cloud shares the page's budget: --max-cloud-points 60000 over the pick's 60 frames is 1000 points
# per frame (of 6000); the page says so and still loads.
must "$p4d" view samples/tabletop_pick samples/tabletop_pick/gt_tracks.h5 --max-cloud-points 60000 \
  -o "$tmp/thin.html" >/dev/null 2>&1
if in_section; then dom "$tmp/thin.html" 30 >"$tmp/thin_30.dom"; fi
check "view --max-cloud-points 60000: 1000 points per frame, at most 60000 in all, the page says the cloud is thinned" \
  "$python" - "$tmp/thin.summary.json" "$tmp/thin_30.dom" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["cloud_points_per_frame"] == 1000 and 0 < s["cloud_points"] <= 60000, s
dom = open(sys.argv[2]).read()
assert "cloud thinned to 1000 points per frame (of 6000) over 60 frames" in dom and 'data-ready="1"' in dom
PY
must "$p4d" view samples/tabletop_pick samples/tabletop_pick/gt_tracks.h5 -o "$tmp/full.html" >/dev/null 2>&1
check "view: a short episode's cloud is not thinned (6000 points per frame, no note)" \
  "$python" - "$tmp/full.summary.json" "$tmp/full.html" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["cloud_points_per_frame"] == 6000, s
assert '"points_per_frame":6000' in open(sys.argv[2]).read()
PY

section moving
# A wrist camera (moving, poses per frame) and a fixed one, 12 frames of the pick: the frustum follows the camera.
cp -r samples/scenes "$tmp/wrist_scenes"
sed -i 's|            <geom name="wrist_housing"|            <camera name="wrist" pos="0.07 0 0.01" fovy="75"/>\n&|' \
  "$tmp/wrist_scenes/robot_body.xml"
must "$p4d" simulate render "$tmp/wrist_scenes/tabletop_pick.xml" samples/tabletop_pick/states.csv --cameras wrist \
  --cameras left --robot-root-body robot_base --max-frames 12 -o "$tmp/wrist" >/dev/null 2>&1
must "$p4d" simulate tracks "$tmp/wrist_scenes/tabletop_pick.xml" samples/tabletop_pick/states.csv --cameras wrist \
  --cameras left --robot-root-body robot_base --max-frames 12 --num-points 256 -o "$tmp/wrist_gt.h5" >/dev/null 2>&1
must "$p4d" view "$tmp/wrist" "$tmp/wrist_gt.h5" --gt "$tmp/wrist_gt.h5" -o "$tmp/wrist.html" >/dev/null 2>&1
if in_section; then shoot "$tmp/wrist.html" 11 "$tmp/wrist_11.png"; fi
check "view, moving camera: its 12 poses embedded (moving), the fixed camera's one; loads with no error and draws" \
  bash -c 'no_page_errors "$2.log" && python3 - "$1" "$(stat_of_png "$2")" <<'"'"'PY'"'"'
import json, re, sys
meta = json.loads(re.search(r"<script id=\"p4d-meta\" type=\"application/json\">(.*?)</script>", open(sys.argv[1]).read()).group(1))
cams = {c["name"]: c for c in meta["cameras"]}
assert cams["wrist"]["moving"] and cams["wrist"]["poses"]["count"] == 12 * 16, cams["wrist"]
assert not cams["left"]["moving"] and cams["left"]["poses"]["count"] == 16, cams["left"]
assert [t["name"] for t in meta["tracks"]] == ["tracks", "ground truth"], meta["tracks"]
assert float(sys.argv[2].split()[1]) > 0.05, sys.argv[2]
PY' _ "$tmp/wrist.html" "$tmp/wrist_11.png"

section annotate
printf '[annotate]\noverlay-num-stills = 0\nnum-points = 128\n' >"$tmp/annotate.ini"
must "$p4d" annotate samples/synthetic_tabletop -o "$tmp/a" --options "$tmp/annotate.ini" >/dev/null 2>&1
if in_section; then shoot "$tmp/a/view.html" 5 "$tmp/a_5.png"; fi
check "annotate writes view.html: it loads with no error and draws; --no-view leaves it out" \
  bash -c 'test -s "$1/a/view.html" && no_page_errors "$1/a_5.png.log" &&
    python3 -c "import json, sys; s = json.load(open(sys.argv[1])); assert s[\"view\"][\"frames\"] == 12, s[\"view\"]" "$1/a/summary.json" &&
    "$2" annotate samples/synthetic_tabletop -o "$1/b" --options "$1/annotate.ini" --no-view >/dev/null 2>&1 &&
    test ! -e "$1/b/view.html"' _ "$tmp" "$p4d"

finish
