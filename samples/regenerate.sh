#!/usr/bin/env bash
# Regenerates the bundled samples byte-identically from the code (`p4d synth`). Usage: samples/regenerate.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh" >&2
p4d="$root/build/annotate/p4d"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# synthetic_tabletop: 2 fixed cameras (cam1 with lens distortion), 12 frames, 320x240, 256 ground-truth tracks.
"$p4d" synth "$tmp/synthetic_tabletop" --width 320 --height 240 --frames 12 --cameras 2 --track-points 256 --seed 0
rm -rf "$root/samples/synthetic_tabletop"
mv "$tmp/synthetic_tabletop" "$root/samples/synthetic_tabletop"
echo "regenerated $root/samples/synthetic_tabletop"
