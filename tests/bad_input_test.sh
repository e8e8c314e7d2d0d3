#!/usr/bin/env bash
# The bad-input matrix (issue 18): each case a section (its own CTest entry) that makes one bad input in a fresh
# folder and checks that the command exits 2 with a one-line error naming the file and field, and that no file in
# the folder was created, changed or removed. Usage: tests/bad_input_test.sh PATH_TO_P4D
set -uo pipefail
p4d=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
source "$root/tests/lib.sh"
python=/usr/bin/python3

# A fresh work folder with a writable copy of the synthetic sample as ep/.
fresh() {
  rm -rf "$tmp/w" && mkdir -p "$tmp/w" && cp -r "$root/samples/synthetic_tabletop" "$tmp/w/ep" && chmod -R u+w "$tmp/w"
}
snapshot() { (cd "$tmp/w" && find . -print0 | sort -z | xargs -0 md5sum 2>/dev/null; find . | sort) | md5sum; }
# bad_case NAME MESSAGE -- ARGS...: run p4d ARGS in the work folder; exit 2, an error line with MESSAGE, the
# folder unchanged.
bad_case() {
  local name=$1 message=$2
  shift 3
  in_section || return 0
  local before after rc
  before=$(snapshot)
  (cd "$tmp/w" && "$p4d" "$@" >/dev/null 2>"$tmp/err")
  rc=$?
  after=$(snapshot)
  check "$name: exit 2" test "$rc" -eq 2
  check "$name: one error line naming what is wrong ($message)" \
    bash -c 'test "$(grep -c "^p4d: error: " "$1")" -eq 1 && grep "^p4d: error: " "$1" | grep -qF -- "$2"' _ "$tmp/err" "$message"
  check "$name: nothing created, changed or removed" test "$before" = "$after"
}
png_header() {  # png_header FILE WIDTH HEIGHT: a complete PNG whose header declares WIDTH x HEIGHT
  "$python" - "$@" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
ihdr = struct.pack(">IIBBBBB", int(sys.argv[2]), int(sys.argv[3]), 8, 2, 0, 0, 0)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64))
                              + chunk(b"IEND", b""))
PY
}

section image_empty
if in_section; then fresh; : >"$tmp/w/ep/cam0/rgb/000003.png"; fi
bad_case "an empty (0-byte) colour image" "ep/cam0/rgb/000003.png: image: expected a PNG or JPEG file, found an empty file" -- \
  lift ep --frame 3 -o cloud.ply

section image_huge_header
if in_section; then fresh; png_header "$tmp/w/ep/cam0/rgb/000003.png" 60000 60000; fi
bad_case "a PNG whose header declares 60000 x 60000" "image size: expected at most 268435456 pixels, found 60000x60000" -- \
  lift ep --frame 3 -o cloud.ply

section frame_name_digits
if in_section; then fresh; cp "$tmp/w/ep/cam0/rgb/000003.png" "$tmp/w/ep/cam0/rgb/99999999999999999999999.png"; fi
bad_case "an image named by a 23-digit frame number" "file name: expected a frame number of at most 18 digits" -- info ep

section rig_huge_size
if in_section; then fresh; sed -i '0,/width: 320/s//width: 2000000000/' "$tmp/w/ep/rig.yaml"; fi
bad_case "a rig camera 2e9 pixels wide" "width: expected a number of pixels in [1, 32768], found 2e+09" -- \
  lift ep --frame 0 -o cloud.ply

section rig_tiny_focal
if in_section; then fresh; sed -i '0,/fx: [0-9.]*/s//fx: 1e-310/' "$tmp/w/ep/rig.yaml"; fi
bad_case "a rig camera with fx = 1e-310" "fx: expected a focal length of at least 1 pixel" -- info ep

section target_huge_drawing
if in_section; then
  fresh
  printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"
fi
bad_case "a target drawn at 4e6 px/m" "--pixels-per-m: expected a drawing of at most 32768 px per side" -- \
  target board.yaml -o board.png --pixels-per-m 4e6

section annotate_output_file
if in_section; then fresh; : >"$tmp/w/out"; fi
bad_case "annotate -o naming an existing file" "out: -o: expected an output folder" -- annotate ep -o out

section annotate_output_episode
if in_section; then fresh; fi
bad_case "annotate -o naming the episode itself" "-o: expected an output path that is not one of the command's inputs" -- \
  annotate ep -o ep

section lift_output_input
if in_section; then fresh; fi
bad_case "lift -o naming the episode's rig.yaml" "ep/rig.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  lift ep --frame 0 -o ep/rig.yaml

section lift_output_input_symlink
if in_section; then fresh; ln -s ep/rig.yaml "$tmp/w/alias.yaml"; fi
bad_case "lift -o naming a symlink to the episode's rig.yaml" "alias.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  lift ep --frame 0 -o alias.yaml

section intrinsics_output_input
if in_section; then fresh; fi
bad_case "intrinsics -o naming the episode's rig.yaml" "-o: expected an output path that is not one of the command's inputs" -- \
  intrinsics ep --camera cam0 -o ep/rig.yaml

section npz_huge_shape
if in_section; then
  fresh
  (cd "$tmp/w" && "$p4d" export ep/gt_tracks.h5 -o good.npz --camera cam0 >/dev/null 2>&1)
  "$python" - "$tmp/w/good.npz" "$tmp/w/huge.npz" <<'PY'
import re, sys, zipfile
source, out = zipfile.ZipFile(sys.argv[1]), zipfile.ZipFile(sys.argv[2], "w")
for name in source.namelist():
    data = source.read(name)
    if name == "tracks_XYZ.npy":  # N = 10^17: T x N x 3 x 4 bytes wraps 64 bits
        length = data[8] | (data[9] << 8)
        header = data[10:10 + length].decode()
        changed = re.sub(r"'shape': \((\d+), (\d+), 3\)", "'shape': (\\1, %d, 3)" % 10**17, header)
        changed = changed.rstrip("\n").ljust(len(header) - 1) + "\n"
        data = data[:8] + bytes([len(changed) & 255, len(changed) >> 8]) + changed.encode() + data[10 + length:]
    out.writestr(name, data)
out.close()
PY
  rm "$tmp/w/good.npz"
fi
bad_case "a TAPVid-3D npz declaring 10^17 points" "tracks_XYZ: shape: expected a shape whose size fits the file's" -- \
  eval --gt huge.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section tracks_huge_dims
if in_section; then
  fresh
  "$python" -c "
import h5py, sys
f = h5py.File(sys.argv[1], 'w'); f.attrs['format_version'] = 1
f.create_dataset('points', shape=(100000, 100000, 3), dtype='f4', chunks=(1, 1000, 3), compression='gzip')
f.create_dataset('visible', shape=(100000, 100000), dtype='u1', chunks=(1, 1000))
f.create_dataset('query_frame', data=[0]); f.create_dataset('label', data=[0])" "$tmp/w/huge.h5"
fi
bad_case "a 4 kB tracks file declaring points [1e5, 1e5, 3]" "huge.h5: points: expected at most 2147483648 values" -- \
  export huge.h5 -o huge.ply

section options_unknown_key
if in_section; then fresh; printf '[lift]\nvoxel-size-mm = 5\n' >"$tmp/w/options.ini"; fi
bad_case "an options file with a misspelt key" "options.ini: lift.voxel-size-mm: expected an option of p4d lift (closest: voxel-size-m)" -- \
  lift ep --frame 0 -o cloud.ply --options options.ini

section options_random_bytes
if in_section; then
  fresh
  "$python" -c "import random, sys; r = random.Random(7); open(sys.argv[1], 'wb').write(bytes(r.randrange(1, 256) for _ in range(256)))" \
    "$tmp/w/options.ini"
fi
bad_case "an options file of (seeded) random bytes" "options.ini: " -- lift ep --frame 0 -o cloud.ply --options options.ini

section camera_name_dotdot
if in_section; then fresh; sed -i '0,/name: cam0/s//name: ".."/' "$tmp/w/ep/rig.yaml"; fi
bad_case "a rig camera named '..' (its folder would be outside the output)" "name: expected a folder name (no '/', not starting with '.'), found '..'" -- \
  segment ep -o seg

section tum_nan_quaternion
if in_section; then
  fresh
  mkdir -p "$tmp/w/tum/rgb" "$tmp/w/tum/depth"
  for f in 0 1 2; do
    cp "$tmp/w/ep/cam0/rgb/00000$f.png" "$tmp/w/tum/rgb/$f.png"
    cp "$tmp/w/ep/cam0/depth/00000$f.png" "$tmp/w/tum/depth/$f.png"
    echo "1.$f rgb/$f.png" >>"$tmp/w/tum/rgb.txt"
    echo "1.$f depth/$f.png" >>"$tmp/w/tum/depth.txt"
    echo "1.$f 0 0 1 nan 0 0 1" >>"$tmp/w/tum/groundtruth.txt"
  done
fi
bad_case "a TUM groundtruth.txt with qx = nan" "groundtruth.txt: pose at 1.000000: expected finite values and a non-zero quaternion, found NaN" -- \
  info tum

section tum_zero_quaternion
if in_section; then
  fresh
  mkdir -p "$tmp/w/tum/rgb" "$tmp/w/tum/depth"
  cp "$tmp/w/ep/cam0/rgb/000000.png" "$tmp/w/tum/rgb/0.png"
  cp "$tmp/w/ep/cam0/depth/000000.png" "$tmp/w/tum/depth/0.png"
  echo "1.0 rgb/0.png" >"$tmp/w/tum/rgb.txt"
  echo "1.0 depth/0.png" >"$tmp/w/tum/depth.txt"
  echo "1.0 0 0 1 0 0 0 0" >"$tmp/w/tum/groundtruth.txt"
fi
bad_case "a TUM groundtruth.txt with a zero quaternion" "expected finite values and a non-zero quaternion, found a zero quaternion" -- \
  info tum

section query_pixel_overflow
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,0,4294967456,10\n' >"$tmp/w/queries.csv"; fi
bad_case "a query pixel u = 4294967456 (would wrap into the image)" "query 1: u, v: expected a pixel inside the 320 x 240 image" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section jpeg_trailing_bytes
# Not bad input: a complete JPEG followed by 16 bytes (some cameras append them) is read.
if in_section; then
  rm -rf "$tmp/w" && mkdir -p "$tmp/w" && cp -r "$root/samples/tabletop_pick" "$tmp/w/ep" && chmod -R u+w "$tmp/w"
  printf '0123456789abcdef' >>"$tmp/w/ep/front/rgb/000003.jpg"
fi
must bash -c 'cd "$1" && "$2" lift ep --frame 3 -o cloud.ply >/dev/null 2>&1' _ "$tmp/w" "$p4d"
check "a complete JPEG with 16 trailing bytes is read (not refused as truncated)" test -s "$tmp/w/cloud.ply"

finish
