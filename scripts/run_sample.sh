#!/usr/bin/env bash
# The main job on the bundled sample (samples/tabletop_pick): installs and builds as needed, then describes the
# episode, annotates it end to end (masks -> 1024 sampled queries -> multi-view tracks -> tracks.h5, PLY, the
# offline viewer page view.html, H.264 overlay videos and stills), lifts its first frame to a fused world point cloud, and exports its ground-truth tracks as
# polylines. Outputs: out/sample/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh" >/dev/null
p4d="$root/build/annotate/p4d"
episode="$root/samples/tabletop_pick"  # MuJoCo-rendered pick and place, 3 cameras, 60 frames
out="$root/out/sample"
mkdir -p "$out"
"$p4d" info "$episode" --json "$out/info.json"
rm -rf "$out/annotate"  # the sample's annotation is made afresh (annotate resumes a folder made with the same options)
"$p4d" annotate "$episode" -o "$out/annotate"
"$p4d" lift "$episode" --frame 0 -o "$out/cloud_frame0.ply"
"$p4d" lift "$episode" --all --voxel-size-m 0.005 -o "$out/cloud_all_5mm.ply"
"$p4d" export "$episode/gt_tracks.h5" -o "$out/gt_tracks.ply"
echo
echo "outputs in $out:"
ls -1 "$out" | sed 's/^/  /'
echo "  annotate/overlay: $(ls "$out/annotate/overlay" | tr '\n' ' ')"
echo "  annotate/view.html: the 4D viewer, open it in a browser (file://$out/annotate/view.html)"
