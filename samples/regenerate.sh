#!/usr/bin/env bash
# Regenerates the bundled samples byte-identically from the code and the scene files in samples/scenes/.
# Usage: samples/regenerate.sh [NAME ...]   (default: all of synthetic_tabletop tabletop_pick drawer_open
# apriltag_board). Paths are relative to the project root so that the provenance stored in the outputs (command
# lines) does not depend on where the project lives. PNGs are written at zlib level 9 (--png-compression 9): the
# smallest files for the repository, where P4D's default (1) writes fastest.
# The binary is build/annotate/p4d, built first; or P4D=path/to/p4d (another build folder; nothing is built then).
# Either way it runs under the name build/annotate/p4d, the program name in the stored command lines.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ -n "${P4D:-}" ]; then
  binary=$(realpath "$P4D")
else
  "$root/scripts/build.sh" >&2
  binary=$root/build/annotate/p4d
fi
cd "$root"
p4d() { (exec -a build/annotate/p4d "$binary" "$@"); }
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT
names=("$@")
if [ ${#names[@]} -eq 0 ]; then names=(synthetic_tabletop tabletop_pick drawer_open apriltag_board); fi

# simulate NAME WIDTH HEIGHT IMAGE_FORMAT TRACK_OPTIONS...: script -> render -> ground-truth tracks.
simulate() {
  local name=$1 width=$2 height=$3 format=$4
  shift 4
  local out=samples/$name scene=samples/scenes/$name.xml
  rm -rf "$out"
  mkdir -p "$out"
  p4d simulate script "$scene" "samples/scenes/${name}_motion.yaml" -o "$log/$name.states.csv"
  p4d simulate render "$scene" "$log/$name.states.csv" -o "$out" --width "$width" --height "$height" \
    --image-format "$format" --jpeg-quality 90 --png-compression 9 --summary "$log/$name.render.json" "$@" >&2
  cp "$log/$name.states.csv" "$out/states.csv"
  p4d simulate tracks "$scene" "$out/states.csv" -o "$out/gt_tracks.h5" --width "$width" --height "$height" \
    "${track_options[@]}" >&2
  echo "regenerated $root/$out"
}

for name in "${names[@]}"; do
  case $name in
    synthetic_tabletop)
      # 2 fixed cameras (cam1 with lens distortion), 12 frames, 320x240, 256 ground-truth tracks.
      rm -rf "$log/synthetic_tabletop"
      p4d synth "$log/synthetic_tabletop" --width 320 --height 240 --num-frames 12 --num-cameras 2 \
        --num-track-points 256 --seed 0 --png-compression 9 >&2
      rm -rf samples/synthetic_tabletop
      mv "$log/synthetic_tabletop" samples/synthetic_tabletop
      echo "regenerated $root/samples/synthetic_tabletop"
      ;;
    tabletop_pick)
      track_options=(--robot-root-body robot_base --cube-center-m -0.1 0 0.25 --cube-side-m 1.2)
      simulate tabletop_pick 320 240 jpg --robot-root-body robot_base
      ;;
    drawer_open)
      track_options=(--robot-root-body robot_base --cube-center-m -0.05 0 0.25 --cube-side-m 1.2)
      simulate drawer_open 320 240 jpg --robot-root-body robot_base
      ;;
    apriltag_board)
      p4d target samples/scenes/apriltag_board.yaml -o samples/scenes/apriltag_board.png --pixels-per-m 4000 \
        --png-compression 9
      track_options=(--cube-center-m 0 0 0.4 --cube-side-m 1.0 --num-points 512 --robot-share 0)
      simulate apriltag_board 640 480 png
      ;;
    *)
      echo "unknown sample '$name' (expected synthetic_tabletop, tabletop_pick, drawer_open or apriltag_board)" >&2
      exit 2
      ;;
  esac
done
