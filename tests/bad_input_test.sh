#!/usr/bin/env bash
# The bad-input matrix (issue 18): each case a section (its own CTest entry) that makes one bad input in a fresh
# folder and checks that the command exits 2 with a one-line error naming the file and field, and that no file in
# the folder was created, changed or removed. Usage: tests/bad_input_test.sh PATH_TO_P4D
set -uo pipefail
source "$(dirname "$0")/lib.sh" "$@"

# A fresh work folder with a writable copy of the synthetic sample as ep/.
fresh() {
  rm -rf "$tmp/w" && mkdir -p "$tmp/w" && cp -r "$root/samples/synthetic_tabletop" "$tmp/w/ep" && chmod -R u+w "$tmp/w"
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
expect_bad_input --in "$tmp/w" "an empty (0-byte) colour image" "ep/cam0/rgb/000003.png: image: expected a PNG or JPEG file, found an empty file" -- \
  lift ep --frame 3 -o cloud.ply

section image_huge_header
if in_section; then fresh; png_header "$tmp/w/ep/cam0/rgb/000003.png" 60000 60000; fi
expect_bad_input --in "$tmp/w" "a PNG whose header declares 60000 x 60000" "image size: expected at most 268435456 pixels, found 60000x60000" -- \
  lift ep --frame 3 -o cloud.ply

section frame_name_digits
if in_section; then fresh; cp "$tmp/w/ep/cam0/rgb/000003.png" "$tmp/w/ep/cam0/rgb/99999999999999999999999.png"; fi
expect_bad_input --in "$tmp/w" "an image named by a 23-digit frame number" "file name: expected a frame number of at most 18 digits" -- info ep

section rig_huge_size
if in_section; then fresh; sed -i '0,/width: 320/s//width: 2000000000/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera 2e9 pixels wide" "width: expected a number of pixels in [1, 32768], found 2e+09" -- \
  lift ep --frame 0 -o cloud.ply

section rig_tiny_focal
if in_section; then fresh; sed -i '0,/fx: [0-9.]*/s//fx: 1e-310/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera with fx = 1e-310" "fx: expected a focal length of at least 1 pixel" -- info ep

section target_huge_drawing
if in_section; then
  fresh
  printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"
fi
expect_bad_input --in "$tmp/w" "a target drawn at 4e6 px/m" "--pixels-per-m: expected a drawing of at most 32768 px per side" -- \
  target board.yaml -o board.png --pixels-per-m 4e6

section annotate_output_file
if in_section; then fresh; : >"$tmp/w/out"; fi
expect_bad_input --in "$tmp/w" "annotate -o naming an existing file" "out: -o: expected an output folder" -- annotate ep -o out

section annotate_output_episode
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "annotate -o naming the episode itself" "-o: expected an output path that is not one of the command's inputs" -- \
  annotate ep -o ep

section lift_output_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "lift -o naming the episode's rig.yaml" "ep/rig.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  lift ep --frame 0 -o ep/rig.yaml

section lift_output_input_symlink
if in_section; then fresh; ln -s ep/rig.yaml "$tmp/w/alias.yaml"; fi
expect_bad_input --in "$tmp/w" "lift -o naming a symlink to the episode's rig.yaml" "alias.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  lift ep --frame 0 -o alias.yaml

section intrinsics_output_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "intrinsics -o naming the episode's rig.yaml" "-o: expected an output path that is not one of the command's inputs" -- \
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
expect_bad_input --in "$tmp/w" "a TAPVid-3D npz declaring 10^17 points" "tracks_XYZ: shape: expected a shape whose size fits the file's" -- \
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
expect_bad_input --in "$tmp/w" "a 4 kB tracks file declaring points [1e5, 1e5, 3]" "huge.h5: points: expected at most 2147483648 values" -- \
  export huge.h5 -o huge.ply

section options_unknown_key
if in_section; then fresh; printf '[lift]\nvoxel-size-mm = 5\n' >"$tmp/w/options.ini"; fi
expect_bad_input --in "$tmp/w" "an options file with a misspelt key" "options.ini: lift.voxel-size-mm: expected an option of p4d lift (closest: voxel-size-m)" -- \
  lift ep --frame 0 -o cloud.ply --options options.ini

section options_random_bytes
if in_section; then
  fresh
  "$python" -c "import random, sys; r = random.Random(7); open(sys.argv[1], 'wb').write(bytes(r.randrange(1, 256) for _ in range(256)))" \
    "$tmp/w/options.ini"
fi
expect_bad_input --in "$tmp/w" "an options file of (seeded) random bytes" "options.ini: " -- lift ep --frame 0 -o cloud.ply --options options.ini

section camera_name_dotdot
if in_section; then fresh; sed -i '0,/name: cam0/s//name: ".."/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera named '..' (its folder would be outside the output)" "name: expected a folder name (no '/', not starting with '.'), found '..'" -- \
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
expect_bad_input --in "$tmp/w" "a TUM groundtruth.txt with qx = nan" "groundtruth.txt: pose at 1.000000: expected finite values and a non-zero quaternion, found NaN" -- \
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
expect_bad_input --in "$tmp/w" "a TUM groundtruth.txt with a zero quaternion" "expected finite values and a non-zero quaternion, found a zero quaternion" -- \
  info tum

section query_pixel_overflow
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,0,4294967456,10\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query pixel u = 4294967456 (would wrap into the image)" "query 1: u, v: expected a pixel inside the 320 x 240 image" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section jpeg_trailing_bytes
# Not bad input: a complete JPEG followed by 16 bytes (some cameras append them) is read.
if in_section; then
  rm -rf "$tmp/w" && mkdir -p "$tmp/w" && cp -r "$root/samples/tabletop_pick" "$tmp/w/ep" && chmod -R u+w "$tmp/w"
  printf '0123456789abcdef' >>"$tmp/w/ep/front/rgb/000003.jpg"
fi
must bash -c 'cd "$1" && "$2" lift ep --frame 3 -o cloud.ply >/dev/null 2>&1' _ "$tmp/w" "$p4d"
check "a complete JPEG with 16 trailing bytes is read (not refused as truncated)" test -s "$tmp/w/cloud.ply"

# ---- More bad-input cases (sections to paste before `finish` in tests/bad_input_test.sh). -------------------------
# Helpers of the sections below (paste them with the sections; they only prepare inputs).

# A fresh work folder with a writable copy of the pick sample (JPEG colour, masks, masks.yaml, actions.csv) as ep/.
fresh_pick() {
  rm -rf "$tmp/w" && mkdir -p "$tmp/w" && cp -r "$root/samples/tabletop_pick" "$tmp/w/ep" && chmod -R u+w "$tmp/w"
}
# The sample scenes (MJCF models, motion scripts) as scenes/ of the work folder.
copy_scenes() { cp -r "$root/samples/scenes" "$tmp/w/scenes" && chmod -R u+w "$tmp/w/scenes"; }
# moving_cam0: ep's cam0 becomes a moving camera with ep/cam0/poses.txt (its fixed pose at each of the 12 frames).
moving_cam0() {
  "$python" - "$tmp/w/ep/rig.yaml" <<'PY'
import os, re, sys
import numpy as np
rig = sys.argv[1]
text = open(rig).read()
m = re.search(r"    world_from_camera:\n((?:      - \[.*\]\n){4})", text)
M = np.array([[float(x) for x in line.strip()[3:-1].split(",")] for line in m.group(1).splitlines()])
R, t = M[:3, :3], M[:3, 3]
w = np.sqrt(1 + np.trace(R)) / 2
q = [(R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w]
open(rig, "w").write(text[:m.start()] + "    world_from_camera_file: cam0/poses.txt\n" + text[m.end():])
with open(os.path.join(os.path.dirname(rig), "cam0", "poses.txt"), "w") as f:
    f.write("# frame tx ty tz qx qy qz qw\n")
    for frame in range(12):
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n" % ((frame,) + tuple(t) + tuple(q)))
PY
}
# cam1_intrinsics_file FORMAT: ep's cam1 takes its intrinsics from ep/cam1_info.yaml (p4d intrinsics, opencv|ros).
cam1_intrinsics_file() {
  (cd "$tmp/w" && "$p4d" intrinsics ep --camera cam1 --format "$1" -o ep/cam1_info.yaml >/dev/null 2>&1)
  "$python" - "$tmp/w/ep/rig.yaml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
i = text.index("  - name: cam1")
camera = re.sub(r"    width:.*?    depth_scale_m", "    intrinsics_file: cam1_info.yaml\n    depth_scale_m", text[i:], flags=re.S)
open(sys.argv[1], "w").write(text[:i] + camera)
PY
}
# tum_folder: tum/, a 4-frame TUM RGB-D folder made of cam0's frames (rgb.txt, depth.txt, groundtruth.txt at
# 1.0 .. 1.3 s, and intrinsics.yaml).
tum_folder() {
  mkdir -p "$tmp/w/tum/rgb" "$tmp/w/tum/depth"
  for f in 0 1 2 3; do
    cp "$tmp/w/ep/cam0/rgb/00000$f.png" "$tmp/w/tum/rgb/$f.png"
    cp "$tmp/w/ep/cam0/depth/00000$f.png" "$tmp/w/tum/depth/$f.png"
    echo "1.$f rgb/$f.png" >>"$tmp/w/tum/rgb.txt"
    echo "1.$f depth/$f.png" >>"$tmp/w/tum/depth.txt"
    echo "1.$f 0 0 1 0 0 0 1" >>"$tmp/w/tum/groundtruth.txt"
  done
  (cd "$tmp/w" && "$p4d" intrinsics ep --camera cam0 -o tum/intrinsics.yaml >/dev/null 2>&1)
}
# tracks_edit SRC DST PYTHON: DST is a copy of the tracks file SRC changed by PYTHON (h5py file `f`, numpy `np`).
tracks_edit() {
  "$python" - "$@" <<'PY'
import shutil, sys
import h5py, numpy as np
shutil.copy(sys.argv[1], sys.argv[2])
f = h5py.File(sys.argv[2], "r+")
exec(sys.argv[3])
f.close()
PY
}
# tracks_frames SRC DST T: DST is the tracks file SRC cut to its first T frames (query frames 0).
tracks_frames() {
  tracks_edit "$1" "$2" "
for k in ['points', 'visible', 'visible_per_camera', 'frame_numbers', 'timestamps_s']:
    d = f[k][...]; attrs = dict(f[k].attrs); del f[k]
    ds = f.create_dataset(k, data=d[:, :$3] if k == 'visible_per_camera' else d[:$3])
    for a, v in attrs.items(): ds.attrs[a] = v
f['query_frame'][...] = 0"
}
# npz_edit DST PYTHON: DST is ep/gt_tracks.h5 exported for cam0 (TAPVid-3D npz) and changed by PYTHON (arrays in
# dict `d`, numpy `np`; saved with numpy.savez).
npz_edit() {
  (cd "$tmp/w" && "$p4d" export ep/gt_tracks.h5 -o good.npz --camera cam0 >/dev/null 2>&1)
  "$python" - "$tmp/w/good.npz" "$1" "$2" <<'PY'
import sys
import numpy as np
d = dict(np.load(sys.argv[1]))
exec(sys.argv[3])
np.savez(sys.argv[2], **d)
PY
  rm "$tmp/w/good.npz"
}
# robomimic_demo FILE [PYTHON]: a small robomimic file, data/demo_0 with one camera 'agentview' (4 frames 64x48,
# metric depth 0.6 m, camera_info as dataset_states_to_obs.py writes it); PYTHON may change it (h5py file `f`).
robomimic_demo() {
  "$python" - "$1" "${2:-}" <<'PY'
import json, sys
import h5py, numpy as np
f = h5py.File(sys.argv[1], "w")
demo = f.create_group("data/demo_0")
K = [[50.0, 0, 32], [0, 50.0, 24], [0, 0, 1]]
E = [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1.0], [0, 0, 0, 1]]
demo.attrs["camera_info"] = json.dumps({"agentview": {"intrinsics": K, "extrinsics": E}})
demo.create_dataset("obs/agentview_image", data=np.full((4, 48, 64, 3), 128, np.uint8))
demo.create_dataset("obs/agentview_depth", data=np.full((4, 48, 64, 1), 0.6, np.float32))
demo.create_dataset("actions", data=np.zeros((4, 7)))
exec(sys.argv[2])
f.close()
PY
}
# seeded_bytes FILE N SEED: N seeded random bytes.
seeded_bytes() {
  "$python" -c "import random, sys; r = random.Random(int(sys.argv[3])); open(sys.argv[1], 'wb').write(bytes(r.randrange(256) for _ in range(int(sys.argv[2]))))" "$@"
}

# ---- Colour images ------------------------------------------------------------------------------------------------

section rgb_truncated_png
if in_section; then fresh; head -c 1000 "$tmp/w/ep/cam0/rgb/000003.png" >"$tmp/w/cut" && mv "$tmp/w/cut" "$tmp/w/ep/cam0/rgb/000003.png"; fi
expect_bad_input --in "$tmp/w" "a colour PNG cut after 1000 bytes" "ep/cam0/rgb/000003.png: image: expected a decodable PNG or JPEG, found a truncated file (1000 bytes, no end marker)" -- \
  lift ep --frame 3 -o cloud.ply

section rgb_random_bytes
if in_section; then fresh; seeded_bytes "$tmp/w/ep/cam0/rgb/000003.png" 5000 11; fi
expect_bad_input --in "$tmp/w" "a colour image of 5000 (seeded) random bytes (no PNG or JPEG signature)" "ep/cam0/rgb/000003.png: image: expected a PNG or JPEG file, found another format" -- \
  lift ep --frame 3 -o cloud.ply

section rgb_16bit
if in_section; then fresh; cp "$tmp/w/ep/cam0/depth/000003.png" "$tmp/w/ep/cam0/rgb/000003.png"; fi
expect_bad_input --in "$tmp/w" "a 16-bit single-channel PNG as the colour image" "ep/cam0/rgb/000003.png: colour image: expected 8-bit grey, RGB or RGBA, found 16-bit 1-channel 320x240" -- \
  lift ep --frame 3 -o cloud.ply

section rgb_wrong_size
if in_section; then
  fresh
  "$python" - "$tmp/w/ep/cam0/rgb/000003.png" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
raw = b"".join(b"\0" + b"\x40" * (160 * 3) for _ in range(120))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 160, 120, 8, 2, 0, 0, 0))
                              + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
fi
expect_bad_input --in "$tmp/w" "a 160x120 colour image in a 320x240 camera" "ep/cam0/rgb/000003.png: colour image size: expected 320x240 (camera 'cam0' in the rig), found 160x120" -- \
  lift ep --frame 3 -o cloud.ply

section jpeg_truncated
if in_section; then fresh_pick; head -c 3000 "$tmp/w/ep/front/rgb/000003.jpg" >"$tmp/w/cut" && mv "$tmp/w/cut" "$tmp/w/ep/front/rgb/000003.jpg"; fi
expect_bad_input --in "$tmp/w" "a JPEG cut after 3000 bytes" "ep/front/rgb/000003.jpg: image: expected a decodable PNG or JPEG, found a truncated file (3000 bytes, no end marker)" -- \
  lift ep --frame 3 -o cloud.ply

section image_symlink_loop
if in_section; then fresh; rm "$tmp/w/ep/cam0/rgb/000003.png"; ln -s 000003.png "$tmp/w/ep/cam0/rgb/000003.png"; fi
expect_bad_input --in "$tmp/w" "a colour image that is a symlink to itself" "ep/cam0/rgb/000003.png: file system: expected an accessible path, found Too many levels of symbolic links" -- \
  lift ep --frame 3 -o cloud.ply

section image_dangling_symlink
if in_section; then fresh; rm "$tmp/w/ep/cam0/rgb/000003.png"; ln -s gone.png "$tmp/w/ep/cam0/rgb/000003.png"; fi
expect_bad_input --in "$tmp/w" "a colour image that is a symlink to nothing" "ep/cam0/rgb: frame 3: expected an image for every frame of ep/cam0/depth, found none" -- \
  lift ep --frame 3 -o cloud.ply

# ---- Depth images -------------------------------------------------------------------------------------------------

section depth_8bit
if in_section; then fresh; cp "$tmp/w/ep/cam0/mask/000003.png" "$tmp/w/ep/cam0/depth/000003.png"; fi
expect_bad_input --in "$tmp/w" "an 8-bit depth image" "ep/cam0/depth/000003.png: depth image: expected 16-bit single-channel PNG, found 8-bit 1-channel 320x240" -- \
  lift ep --frame 3 -o cloud.ply

section depth_rgb
if in_section; then fresh; cp "$tmp/w/ep/cam0/rgb/000003.png" "$tmp/w/ep/cam0/depth/000003.png"; fi
expect_bad_input --in "$tmp/w" "a colour image as the depth image" "ep/cam0/depth/000003.png: depth image: expected 16-bit single-channel PNG, found 8-bit 3-channel 320x240" -- \
  info ep

section depth_wrong_size
if in_section; then
  fresh
  "$python" - "$tmp/w/ep/cam0/depth/000003.png" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
raw = b"".join(b"\0" + b"\x10\x00" * 160 for _ in range(120))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 160, 120, 16, 0, 0, 0, 0))
                              + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
fi
expect_bad_input --in "$tmp/w" "a 160x120 depth image in a 320x240 camera" "ep/cam0/depth/000003.png: depth image size: expected 320x240 (camera 'cam0' in the rig), found 160x120" -- \
  lift ep --frame 3 -o cloud.ply

# ---- Masks --------------------------------------------------------------------------------------------------------

section mask_wrong_size
if in_section; then
  fresh
  "$python" - "$tmp/w/ep/cam0/mask/000003.png" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
raw = b"".join(b"\0" + b"\x01" * 160 for _ in range(120))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 160, 120, 8, 0, 0, 0, 0))
                              + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
fi
expect_bad_input --in "$tmp/w" "a 160x120 mask in a 320x240 camera" "ep/cam0/mask/000003.png: mask image size: expected 320x240 (camera 'cam0' in the rig), found 160x120" -- \
  lift ep --frame 3 -o cloud.ply

section mask_rgb
if in_section; then fresh; cp "$tmp/w/ep/cam0/rgb/000003.png" "$tmp/w/ep/cam0/mask/000003.png"; fi
expect_bad_input --in "$tmp/w" "a colour image as a mask" "ep/cam0/mask/000003.png: mask image: expected 8- or 16-bit single-channel PNG, found 8-bit 3-channel 320x240" -- \
  lift ep --frame 3 -o cloud.ply

# ---- masks.yaml ---------------------------------------------------------------------------------------------------

section masks_yaml_negative_value
if in_section; then fresh_pick; sed -i 's/value: 2,/value: -2,/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "masks.yaml with value -2" "ep/masks.yaml: values[0].value (line 3): expected a mask value in [1, 65535], found -2" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_version_2
if in_section; then fresh_pick; sed -i 's/format_version: 1/format_version: 2/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "masks.yaml with format_version: 2" "ep/masks.yaml: format_version: expected 1, found '2'" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_not_mapping
if in_section; then fresh_pick; printf -- '- {value: 2, label: robot}\n- {value: 10, label: object}\n' >"$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "masks.yaml that is a list, not a mapping" "ep/masks.yaml: document: expected a mapping with format_version and values, found a list of 2" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_missing_label
if in_section; then fresh_pick; sed -i '0,/, label: robot}/s//}/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "a masks.yaml entry without its label" "ep/masks.yaml: values[0].label: expected a value, found nothing (field missing)" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_unknown_label
if in_section; then fresh_pick; sed -i 's/label: object}/label: thing}/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "a masks.yaml label that is neither robot nor object" "ep/masks.yaml: values[8].label (line 11): expected robot or object, found 'thing'" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_duplicate_value
if in_section; then fresh_pick; sed -i 's/value: 3,/value: 2,/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "a mask value listed twice in masks.yaml" "ep/masks.yaml: values[1].value (line 4): expected each mask value listed once, found 2 again" -- \
  track ep -o tracks.h5 --num-points 16

section masks_yaml_value_too_big
if in_section; then fresh_pick; sed -i 's/value: 2,/value: 100000,/' "$tmp/w/ep/masks.yaml"; fi
expect_bad_input --in "$tmp/w" "a masks.yaml value no 16-bit mask can hold (100000)" "ep/masks.yaml: values[0].value (line 3): expected a mask value in [1, 65535], found 100000" -- \
  track ep -o tracks.h5 --num-points 16

# ---- rig.yaml -----------------------------------------------------------------------------------------------------

section rig_missing_fx
if in_section; then fresh; sed -i '0,/^    fx: .*/{/^    fx: .*/d}' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera without fx" "ep/rig.yaml: cameras[0].fx: expected a value, found nothing (field missing)" -- info ep

section rig_fx_string
if in_section; then fresh; sed -i '0,/fx: [0-9.]*/s//fx: big/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera with fx: big" "ep/rig.yaml: cameras[0].fx: expected a number (pixels), found 'big'" -- info ep

section rig_not_orthonormal
if in_section; then fresh; sed -i '0,/0.58430472584507587/s//0.7/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a world_from_camera whose rotation is not orthonormal" "ep/rig.yaml: cameras[0].world_from_camera: expected a rigid 4x4 transform, found rotation block not orthonormal" -- \
  info ep

section rig_reflection
if in_section; then
  fresh
  sed -i '0,/0.58430472584507587/s//-0.58430472584507587/; 0,/0.81153434145149439,/s//-0.81153434145149439,/' "$tmp/w/ep/rig.yaml"
fi
expect_bad_input --in "$tmp/w" "a world_from_camera whose rotation is a reflection" "ep/rig.yaml: cameras[0].world_from_camera: expected a rigid 4x4 transform, found a reflection (rotation determinant -1)" -- \
  info ep

section rig_nan_pose
if in_section; then fresh; sed -i '0,/0.58430472584507587/s//.nan/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a world_from_camera with NaN" "ep/rig.yaml: cameras[0].world_from_camera: expected a rigid 4x4 transform, found non-finite entries" -- \
  info ep

section rig_duplicate_names
if in_section; then fresh; sed -i 's/name: cam1/name: cam0/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "two rig cameras named cam0" "ep/rig.yaml: cameras[1].name: expected a unique camera name, found 'cam0' twice" -- info ep

section rig_version_2
if in_section; then fresh; sed -i 's/format_version: 1/format_version: 2/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "rig.yaml with format_version: 2" "ep/rig.yaml: format_version: expected 1, found 2" -- info ep

section rig_both_poses
if in_section; then fresh; sed -i '0,/depth_scale_m: 0.0001/s//depth_scale_m: 0.0001\n    world_from_camera_file: cam0\/poses.txt/' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera with world_from_camera and world_from_camera_file" "ep/rig.yaml: cameras[0].world_from_camera: expected exactly one of world_from_camera and world_from_camera_file, found both" -- \
  info ep

section rig_unknown_key
if in_section; then fresh; sed -i '0,/^    fx: /s//    distortion_modle: opencv\n    fx: /' "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig camera with a misspelt key (distortion_modle)" "ep/rig.yaml: cameras[0].distortion_modle: expected a key of this format (closest: distortion_model), found an unknown key" -- \
  info ep

section rig_symlink_loop
if in_section; then fresh; rm "$tmp/w/ep/rig.yaml"; ln -s rig.yaml "$tmp/w/ep/rig.yaml"; fi
expect_bad_input --in "$tmp/w" "rig.yaml a symlink to itself" "ep/rig.yaml: file system: expected an accessible path, found Too many levels of symbolic links" -- info ep

section camera_folder_symlink_loop
if in_section; then fresh; rm -rf "$tmp/w/ep/cam1"; ln -s cam1 "$tmp/w/ep/cam1"; fi
expect_bad_input --in "$tmp/w" "a camera folder that is a symlink to itself" "ep/cam1/rgb: file system: expected an accessible path, found Too many levels of symbolic links" -- info ep

section episode_symlink_loop
if in_section; then fresh; ln -s loop "$tmp/w/loop"; fi
expect_bad_input --in "$tmp/w" "an episode folder that is a symlink to itself" "loop: file system: expected an accessible path, found Too many levels of symbolic links" -- info loop

# ---- Intrinsics files ---------------------------------------------------------------------------------------------

section intrinsics_ros_short_matrix
if in_section; then
  fresh; cam1_intrinsics_file ros
  sed -i 's/data: \[277.12812921102039, 0, 161, 0, 277.4052573402314, 118.5, 0, 0, 1\]/data: [277.1, 0, 161, 0, 277.4, 118.5, 0, 0]/' "$tmp/w/ep/cam1_info.yaml"
fi
expect_bad_input --in "$tmp/w" "a ROS camera_info with 8 camera_matrix values" "ep/cam1_info.yaml: camera_matrix.data: expected a list of 9 numbers, found a list of 8" -- info ep

section intrinsics_rational_model
if in_section; then
  fresh; cam1_intrinsics_file opencv
  "$python" - "$tmp/w/ep/cam1_info.yaml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
text = re.sub(r"distortion_coefficients: !!opencv-matrix\n.*", "distortion_coefficients: !!opencv-matrix\n   rows: 8\n   cols: 1\n"
              "   dt: d\n   data: [ -0.12, 0.05, 0.0008, -0.0005, 0., 0.3, 0., 0. ]\n", text, flags=re.S)
open(sys.argv[1], "w").write(text)
PY
fi
expect_bad_input --in "$tmp/w" "OpenCV intrinsics with the rational model's k4 set" "ep/cam1_info.yaml: distortion_coefficients: expected only k1 k2 p1 p2 k3 non-zero (rational and prism models are not supported), found coefficient 5 non-zero" -- \
  info ep

section intrinsics_file_missing
if in_section; then fresh; cam1_intrinsics_file ros; rm "$tmp/w/ep/cam1_info.yaml"; fi
expect_bad_input --in "$tmp/w" "a rig naming an intrinsics_file that is not there" "ep/cam1_info.yaml: file: expected a readable file, found no such file" -- info ep

section intrinsics_opencv_truncated
if in_section; then fresh; cam1_intrinsics_file opencv; head -c 150 "$tmp/w/ep/cam1_info.yaml" >"$tmp/w/cut" && mv "$tmp/w/cut" "$tmp/w/ep/cam1_info.yaml"; fi
expect_bad_input --in "$tmp/w" "OpenCV intrinsics cut inside the camera matrix" "ep/cam1_info.yaml: YAML syntax: expected an OpenCV FileStorage YAML file, found an error at line 9" -- \
  info ep

section intrinsics_control_bytes
if in_section; then fresh; cam1_intrinsics_file ros; sed -i 's/image_height: 240/image_height: "\\x01\\x02"/' "$tmp/w/ep/cam1_info.yaml"; fi
expect_bad_input --in "$tmp/w" "ROS intrinsics whose image_height is two control bytes (printed as ?)" "ep/cam1_info.yaml: image_height: expected an integer number of pixels, found '\x01\x02'" -- \
  info ep

# ---- Per-frame pose files -----------------------------------------------------------------------------------------

section poses_seven_columns
if in_section; then fresh; moving_cam0; sed -i '5s/ [^ ]*$//' "$tmp/w/ep/cam0/poses.txt"; fi
expect_bad_input --in "$tmp/w" "a poses.txt line without qw" "ep/cam0/poses.txt: line 5: expected 'frame tx ty tz qx qy qz qw' (8 fields), found 7 fields" -- info ep

section poses_nan
if in_section; then fresh; moving_cam0; sed -i '5s/^3 [^ ]*/3 nan/' "$tmp/w/ep/cam0/poses.txt"; fi
expect_bad_input --in "$tmp/w" "a poses.txt line with tx = nan" "ep/cam0/poses.txt: line 5: tx: expected a finite number, found 'nan'" -- info ep

section poses_non_unit_quaternion
if in_section; then fresh; moving_cam0; sed -i '5s/.*/3 0.5 -0.36 0.42 0.4 0.4 0.4 0.4/' "$tmp/w/ep/cam0/poses.txt"; fi
expect_bad_input --in "$tmp/w" "a poses.txt quaternion of norm 0.8" "ep/cam0/poses.txt: line 5: expected a unit quaternion, found norm 0.8" -- info ep

section poses_duplicate_frame
if in_section; then fresh; moving_cam0; sed -i '5s/^3 /2 /' "$tmp/w/ep/cam0/poses.txt"; fi
expect_bad_input --in "$tmp/w" "a poses.txt with frame 2 twice" "ep/cam0/poses.txt: line 5: expected one pose per frame, found frame 2 twice" -- info ep

section poses_fewer_rows
if in_section; then fresh; moving_cam0; sed -i '$d' "$tmp/w/ep/cam0/poses.txt"; fi
expect_bad_input --in "$tmp/w" "a poses.txt without the last frame's pose" "ep/cam0/poses.txt: frame 11: expected a world_from_camera pose for every frame of camera 'cam0', found no pose" -- \
  lift ep --frame 3 -o cloud.ply

# ---- TUM lists ----------------------------------------------------------------------------------------------------

section tum_all_files_missing
if in_section; then fresh; tum_folder; rm "$tmp/w/tum/rgb/"*.png; fi
expect_bad_input --in "$tmp/w" "a TUM rgb.txt whose every file is missing" "tum/rgb.txt: frames: expected at least 1 RGB frame(s) with their files, depth and a pose within 0.020000 s, found 0 of 4 (4 with missing files" -- \
  info tum

section tum_min_frames_missing_file
if in_section; then fresh; tum_folder; rm "$tmp/w/tum/depth/2.png"; fi
expect_bad_input --in "$tmp/w" "a TUM depth file missing with --tum-min-frames 4" "tum/rgb.txt: frames: expected at least 4 RGB frame(s) with their files, depth and a pose within 0.020000 s, found 3 of 4 (1 with missing files" -- \
  info tum --tum-min-frames 4

section tum_garbage_line
if in_section; then fresh; tum_folder; echo "hello" >>"$tmp/w/tum/rgb.txt"; fi
expect_bad_input --in "$tmp/w" "a TUM rgb.txt line that is no entry" "tum/rgb.txt: line 5: expected 'timestamp ...', found 'hello'" -- info tum

section tum_groundtruth_short_line
if in_section; then fresh; tum_folder; sed -i '2s/.*/1.1 0 0 1 0 0/' "$tmp/w/tum/groundtruth.txt"; fi
expect_bad_input --in "$tmp/w" "a TUM groundtruth.txt line of 6 values" "tum/groundtruth.txt: line 2: expected a timestamp and 7 fields, found '1.1 0 0 1 0 0'" -- info tum

# (Lines out of time order are sorted by design, ReadTumList; a timestamp twice is ambiguous.)
section tum_rgb_duplicate_timestamp
if in_section; then fresh; tum_folder; sed -i '3s/^1.2/1.1/' "$tmp/w/tum/rgb.txt"; fi
expect_bad_input --in "$tmp/w" "a TUM rgb.txt with two images at 1.1 s" "tum/rgb.txt: line 3: expected one entry per timestamp, found 1.1 twice" -- \
  info tum

section tum_groundtruth_duplicate_timestamp
if in_section; then fresh; tum_folder; sed -i '3s/.*/1.1 5 5 5 0 0 0 1/' "$tmp/w/tum/groundtruth.txt"; fi
expect_bad_input --in "$tmp/w" "a TUM groundtruth.txt with two different poses at 1.1 s" "tum/groundtruth.txt: line 3: expected one pose per timestamp, found 1.1 twice" -- \
  info tum

section tum_control_bytes
if in_section; then fresh; tum_folder; printf '\001\002garbage\n' >>"$tmp/w/tum/rgb.txt"; fi
expect_bad_input --in "$tmp/w" "a TUM rgb.txt line with control bytes (printed as ?)" "tum/rgb.txt: line 5: expected 'timestamp ...', found '\x01\x02garbage'" -- info tum

# ---- timestamps.txt -----------------------------------------------------------------------------------------------

section timestamps_not_monotonic
if in_section; then fresh; sed -i 's/^1 .*/1 5.0/' "$tmp/w/ep/timestamps.txt"; fi
expect_bad_input --in "$tmp/w" "a timestamps.txt whose frame 1 is at 5 s and frame 2 at 0.067 s" "ep/timestamps.txt: frame 2: expected a time after the previous frame's (5 s), found 0.0666667 s" -- info ep

# ---- Tracks files (HDF5) ------------------------------------------------------------------------------------------

section tracks_missing_points
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "del f['points']"; fi
expect_bad_input --in "$tmp/w" "a tracks file without points" "bad.h5: points: expected a dataset, found none" -- export bad.h5 -o bad.ply

section tracks_points_2d
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "p = f['points'][...]; del f['points']; f['points'] = p[:, :, 0]"; fi
expect_bad_input --in "$tmp/w" "tracks points of shape [T, N]" "bad.h5: points: expected a 3-dimensional dataset, found shape [12, 256]" -- export bad.h5 -o bad.ply

section tracks_visible_n_mismatch
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "v = f['visible'][...]; del f['visible']; f['visible'] = v[:, :100]"; fi
expect_bad_input --in "$tmp/w" "tracks with 256 points but visible for 100" "bad.h5: visible: expected shape [12, 256], found shape [12, 100]" -- export bad.h5 -o bad.ply

section tracks_version_99
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "f.attrs['format_version'] = 99"; fi
expect_bad_input --in "$tmp/w" "a tracks file of format_version 99" "bad.h5: attribute format_version: expected 1, found 99" -- export bad.h5 -o bad.ply

section tracks_version_string
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "f.attrs['format_version'] = '1'"; fi
expect_bad_input --in "$tmp/w" "a tracks file whose format_version is the string '1'" "bad.h5: attribute format_version: expected an integer attribute, found a string" -- \
  export bad.h5 -o bad.ply

section tracks_nan_point
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "p = f['points'][...]; p[3, 7, 1] = np.nan; f['points'][...] = p"; fi
expect_bad_input --in "$tmp/w" "a tracks point that is NaN" "bad.h5: points: expected finite coordinates, found NaN at frame 3, point 7" -- export bad.h5 -o bad.ply

section tracks_duplicate_frame_numbers
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/bad.h5" "n = f['frame_numbers'][...]; n[3] = 2; f['frame_numbers'][...] = n"; fi
expect_bad_input --in "$tmp/w" "tracks whose frame_numbers hold 2 twice" "bad.h5: frame_numbers: expected increasing frame numbers, found 2 twice" -- export bad.h5 -o bad.ply

section tracks_truncated_file
if in_section; then fresh; head -c 20000 "$tmp/w/ep/gt_tracks.h5" >"$tmp/w/bad.h5"; fi
expect_bad_input --in "$tmp/w" "a tracks file cut after 20000 bytes" "bad.h5: file: expected an HDF5 tracks file, found a truncated or corrupt HDF5 file" -- export bad.h5 -o bad.ply

section tracks_h5py_utf8_attributes
# Not bad input: the string attributes rewritten by h5py as variable-length UTF-8 (h5py's default) are read.
if in_section; then
  fresh
  tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/utf8.h5" "
for k in ['tool_version', 'command_line', 'options_json', 'rig_yaml', 'episode']:
    v = 'ep' if k == 'episode' else f.attrs[k]
    del f.attrs[k]
    f.attrs.create(k, v, dtype=h5py.string_dtype('utf-8'))
a = f['visible_per_camera'].attrs; del a['camera_names']
a.create('camera_names', ['cam0', 'cam1'], dtype=h5py.string_dtype('utf-8'))"
fi
must bash -c 'cd "$1" && "$2" export ep/utf8.h5 -o utf8.npz --camera cam0 >/dev/null 2>&1' _ "$tmp/w" "$p4d"
check "a tracks file with h5py's UTF-8 string attributes is exported" test -s "$tmp/w/utf8.npz"

section tracks_camera_names_unknown
if in_section; then
  fresh
  tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "a = f['visible_per_camera'].attrs; del a['camera_names']; a.create('camera_names', ['cam0', 'cam7'], dtype=h5py.string_dtype('utf-8'))"
fi
expect_bad_input --in "$tmp/w" "tracks whose per-camera visibility names a camera the rig lacks" "ep/rig.yaml: cameras: expected a camera 'cam7' (scored: named by --cameras or the per-camera visibility of" -- \
  eval --gt ep/bad.h5 --baseline static

section tracks_frames_not_in_episode_npz
if in_section; then fresh; moving_cam0; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "f['frame_numbers'][...] = f['frame_numbers'][...] + 100"; fi
expect_bad_input --in "$tmp/w" "tracks of frames 100..111 exported to npz with a moving camera posed for 0..11" "ep/bad.h5: frame_numbers: expected frames camera 'cam0' of ep/rig.yaml has poses for, found frame 100" -- \
  export ep/bad.h5 -o bad.npz --camera cam0

section viz_tracks_frames_not_in_episode
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "f['frame_numbers'][...] = f['frame_numbers'][...] + 100"; fi
expect_bad_input --in "$tmp/w" "overlays of tracks of frames 100..111 on an episode of frames 0..11" "ep/bad.h5: frame_numbers: expected the frame numbers of episode ep (0..11), found 100..111" -- \
  viz ep ep/bad.h5 -o overlay --codec mjpeg --num-stills 1

section viz_tracks_one_frame
if in_section; then fresh; tracks_frames "$tmp/w/ep/gt_tracks.h5" "$tmp/w/q.h5" 1; fi
expect_bad_input --in "$tmp/w" "overlays of 1-frame tracks on a 12-frame episode (the tracks file is what is wrong; no '1 frames')" "q.h5: frames: expected 12 frames" -- \
  viz ep q.h5 -o overlay --codec mjpeg

section view_tracks_one_frame
if in_section; then fresh; tracks_frames "$tmp/w/ep/gt_tracks.h5" "$tmp/w/q.h5" 1; fi
expect_bad_input --in "$tmp/w" "the viewer of 1-frame tracks on a 12-frame episode (no '1 frames')" "q.h5: frames: expected 12 frames" -- \
  view ep q.h5 -o view.html

section eval_flow_queries_one_frame
if in_section; then fresh; tracks_frames "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/q.h5" 1; fi
expect_bad_input --in "$tmp/w" "the flow baseline from 1-frame ground truth on a 12-frame episode (names the file, not 'queries')" "ep/q.h5: frames: expected 12 frames" -- \
  eval --gt ep/q.h5 --baseline flow --episode ep

# ---- TAPVid-3D npz ------------------------------------------------------------------------------------------------

section npz_extrinsics_zero
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['extrinsics_w2c'][:] = 0"; fi
expect_bad_input --in "$tmp/w" "an npz whose extrinsics_w2c are all zeros" "bad.npz: extrinsics_w2c[0]: expected a rigid transform" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_extrinsics_nan
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['extrinsics_w2c'][2, 0, 0] = np.nan"; fi
expect_bad_input --in "$tmp/w" "an npz with a NaN in extrinsics_w2c (blamed on the extrinsics, not the points)" "bad.npz: extrinsics_w2c[2]: expected a rigid transform" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_missing_visibility
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "del d['visibility']"; fi
expect_bad_input --in "$tmp/w" "an npz without visibility" "bad.npz: visibility: expected an array, found none" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_xyz_int
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['tracks_XYZ'] = (d['tracks_XYZ'] * 1000).astype(np.int32)"; fi
expect_bad_input --in "$tmp/w" "an npz whose tracks_XYZ are int32" "bad.npz: tracks_XYZ: expected dtype <f8 or <f4, found <i4" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_intrinsics_other_camera
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['fx_fy_cx_cy'] = d['fx_fy_cx_cy'] * 2"; fi
expect_bad_input --in "$tmp/w" "an npz whose fx_fy_cx_cy are another camera's" "bad.npz: fx_fy_cx_cy: expected camera 'cam0''s intrinsics" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_queries_frame_range
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['queries_xyt'][4, 2] = 99"; fi
expect_bad_input --in "$tmp/w" "an npz query at frame 99 of 12" "bad.npz: queries_xyt: expected frame indices t in [0, T), found 99" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_visibility_shape
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['visibility'] = d['visibility'][:, :100]"; fi
expect_bad_input --in "$tmp/w" "an npz whose visibility has 100 of 256 points (says what it found)" "bad.npz: visibility: expected shape [12, 256]" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

section npz_fortran_order
if in_section; then fresh; npz_edit "$tmp/w/bad.npz" "d['tracks_XYZ'] = np.asfortranarray(d['tracks_XYZ'])"; fi
expect_bad_input --in "$tmp/w" "an npz array in Fortran order (message in the usual 'file: field:' form)" "bad.npz: tracks_XYZ: fortran_order: expected C order, found Fortran order" -- \
  eval --gt bad.npz --gt-camera cam0 --rig ep/rig.yaml --baseline static

# ---- Query CSV ----------------------------------------------------------------------------------------------------

section query_missing_column
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,0,10\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query row of 3 fields" "queries.csv: line 2: expected 4 fields camera,frame,u,v, found 3" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_non_numeric
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,0,abc,10\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query with u = abc" "queries.csv: line 2: u: expected a number, found 'abc'" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_negative_frame
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,-1,100,100\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query at frame -1" "queries.csv: query 1: frame: expected a whole frame index >= 0, found '-1'" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_frame_overflow
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,99999999999999999999,100,100\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query at a frame of 20 digits" "queries.csv: query 1: frame: expected a whole frame index >= 0, found '99999999999999999999'" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_frame_past_end
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,12,100,100\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query at frame 12 of 12" "queries.csv: query 1: frame: expected a frame index in [0, 12), found 12" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_unknown_camera
if in_section; then fresh; printf 'camera,frame,u,v\ncam9,0,100,100\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query in camera cam9" "queries.csv: query 1: camera: expected a camera of the episode's rig, found 'cam9'" -- \
  track ep --query-pixels queries.csv -o tracks.h5

section query_header_reordered
if in_section; then fresh; printf 'frame,camera,u,v\n0,cam0,100,100\n' >"$tmp/w/queries.csv"; fi
expect_bad_input --in "$tmp/w" "a query header with the columns in another order" "queries.csv: line 1: header: expected camera,frame,u,v, found 'frame,camera,u,v'" -- \
  track ep --query-pixels queries.csv -o tracks.h5

# ---- Options files ------------------------------------------------------------------------------------------------

section options_wrong_type
if in_section; then fresh; printf '[lift]\nvoxel-size-m = "big"\n' >"$tmp/w/options.ini"; fi
expect_bad_input --in "$tmp/w" "an options file with voxel-size-m = \"big\" (names the file and key)" "options.ini: lift.voxel-size-m: expected a value of --voxel-size-m's type (see p4d lift --help), found 'big'" -- \
  lift ep --frame 0 -o cloud.ply --options options.ini

section options_out_of_range
if in_section; then
  fresh
  printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"
  printf '[calibrate]\nmin-views = 0\n' >"$tmp/w/options.ini"
fi
expect_bad_input --in "$tmp/w" "an options file with min-views = 0 (names the flag, not CalibrationOptions.min_views)" "--min-views: CalibrationOptions.min_views = 0 (must be >= 1)" -- \
  calibrate ep --target board.yaml -o rig2.yaml --options options.ini

section options_out_of_range_prefixed
if in_section; then fresh; printf '[annotate]\nsegment-opening-px = 50\n' >"$tmp/w/options.ini"; fi
expect_bad_input --in "$tmp/w" "an annotate options file with segment-opening-px = 50 (names --segment-opening-px)" "--segment-opening-px: SegmentOptions.opening_px = 50 (must be in [0, 10])" -- \
  annotate ep -o out --options options.ini

section options_nan
if in_section; then fresh; printf '[lift]\nmax-depth-m = nan\n' >"$tmp/w/options.ini"; fi
expect_bad_input --in "$tmp/w" "an options file with max-depth-m = nan (says what it must be)" "--max-depth-m: LiftOptions.max_depth_m = nan (must be a finite number" -- \
  lift ep --frame 0 -o cloud.ply --options options.ini

section options_missing_file
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "--options naming no file" "nope.ini was not readable" -- lift ep --frame 0 -o cloud.ply --options nope.ini

section batch_annotate_options_unknown_key
if in_section; then fresh; printf 'path,key\nep,k1\n' >"$tmp/w/m.csv"; printf '[annotate]\nnum-pointz = 5\n' >"$tmp/w/a.ini"; fi
expect_bad_input --in "$tmp/w" "batch --annotate-options with a misspelt key (refused before any entry runs)" "a.ini: annotate.num-pointz: expected an option of p4d annotate (closest: num-points)" -- \
  batch m.csv -o out --annotate-options a.ini

# ---- Motion scripts (p4d simulate script) -------------------------------------------------------------------------

section motion_duration_huge
if in_section; then fresh; copy_scenes; sed -i 's/duration_s: 2.95/duration_s: 1e12/' "$tmp/w/scenes/tabletop_pick_motion.yaml"; fi
expect_bad_input --in "$tmp/w" "a motion script of 1e12 s" "scenes/tabletop_pick_motion.yaml: duration_s: expected a positive duration of at most 10000000 states (duration_s x fps), found 1e12" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

section motion_duration_negative
if in_section; then fresh; copy_scenes; sed -i 's/duration_s: 2.95/duration_s: -1/' "$tmp/w/scenes/tabletop_pick_motion.yaml"; fi
expect_bad_input --in "$tmp/w" "a motion script of -1 s (found -1, not 0)" "scenes/tabletop_pick_motion.yaml: duration_s: expected a positive duration of at most 10000000 states (duration_s x fps), found -1" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

section motion_unknown_key
if in_section; then fresh; copy_scenes; sed -i 's/duration_s: 2.95/duration_s: 2.95\nspeed: 2/' "$tmp/w/scenes/tabletop_pick_motion.yaml"; fi
expect_bad_input --in "$tmp/w" "a motion script with an unknown key" "scenes/tabletop_pick_motion.yaml: speed: expected one of format_version, fps, duration_s, keyframes, grasps, found an unknown field" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

section motion_keyframe_unknown_key
if in_section; then fresh; copy_scenes; sed -i 's/{t: 0.70, joints:/{t: 0.70, joint: {lift: 0.1}, joints:/' "$tmp/w/scenes/tabletop_pick_motion.yaml"; fi
expect_bad_input --in "$tmp/w" "a motion keyframe with an unknown key" "scenes/tabletop_pick_motion.yaml: keyframes[1].joint: expected one of t, joints, found an unknown field" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

section motion_fps_zero
if in_section; then fresh; copy_scenes; sed -i 's/fps: 20/fps: 0/' "$tmp/w/scenes/tabletop_pick_motion.yaml"; fi
expect_bad_input --in "$tmp/w" "a motion script at 0 fps" "scenes/tabletop_pick_motion.yaml: fps: expected a frame rate in (0, 1000], found 0" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

# ---- Calibration targets ------------------------------------------------------------------------------------------

section target_rows_zero
if in_section; then fresh; printf 'format_version: 1\ntype: chessboard\nrows: 0\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"; fi
expect_bad_input --in "$tmp/w" "a chessboard of 0 rows" "board.yaml: rows: expected an integer in [2, 100], found 0" -- target board.yaml -o board.png

section target_square_negative
if in_section; then fresh; printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: -0.025\n' >"$tmp/w/board.yaml"; fi
expect_bad_input --in "$tmp/w" "a chessboard square of -0.025 m" "board.yaml: square_size_m: expected a positive length in metres, found -0.025" -- \
  target board.yaml -o board.png

section target_unknown_type
if in_section; then fresh; printf 'format_version: 1\ntype: aprilgrid\nrows: 6\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"; fi
expect_bad_input --in "$tmp/w" "a target of type aprilgrid (Kalibr's, not read yet)" \
  "board.yaml: type: expected apriltag_grid, chessboard or charuco, found 'aprilgrid'" -- target board.yaml -o board.png

section target_unknown_family
if in_section; then
  fresh
  printf 'format_version: 1\ntype: apriltag_grid\nrows: 4\ncols: 5\ntag_size_m: 0.04\ntag_spacing_m: 0.012\nfamily: tag99\n' >"$tmp/w/board.yaml"
fi
expect_bad_input --in "$tmp/w" "an AprilTag grid of family tag99" "board.yaml: family: expected one of tag36h11 tag25h9 tag16h5 tagStandard41h12, found 'tag99'" -- \
  target board.yaml -o board.png

# ---- MJCF models and robomimic HDF5 -------------------------------------------------------------------------------

section mjcf_malformed
if in_section; then fresh; copy_scenes; head -c 1500 "$tmp/w/scenes/tabletop_pick.xml" >"$tmp/w/scenes/bad.xml"; fi
expect_bad_input --in "$tmp/w" "an MJCF model cut in the middle of an element" "scenes/bad.xml: XML: expected a well-formed MJCF document" -- \
  simulate script scenes/bad.xml scenes/tabletop_pick_motion.yaml -o states.csv

section mjcf_missing_include
if in_section; then fresh; copy_scenes; rm "$tmp/w/scenes/robot_assets.xml"; fi
expect_bad_input --in "$tmp/w" "an MJCF model whose include is missing" "scenes/tabletop_pick.xml: asset files not found: robot_assets.xml" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv

section robomimic_demo_missing
if in_section; then fresh; robomimic_demo "$tmp/w/demo.hdf5"; fi
expect_bad_input --in "$tmp/w" "FILE.hdf5#demo_9 of a file with demo_0 only" "demo.hdf5: data/demo_9: expected a robomimic demo group, found none" -- \
  lift 'demo.hdf5#demo_9' --frame 0 -o cloud.ply

section robomimic_no_data_group
if in_section; then fresh; "$python" -c "import h5py, sys; h5py.File(sys.argv[1], 'w').create_group('other')" "$tmp/w/demo.hdf5"; fi
expect_bad_input --in "$tmp/w" "an HDF5 file without a data group" "demo.hdf5: data: expected" -- info 'demo.hdf5#demo_0'

section robomimic_demo_not_a_number
if in_section; then fresh; robomimic_demo "$tmp/w/demo.hdf5"; fi
expect_bad_input --in "$tmp/w" "FILE.hdf5#demo_x" "demo.hdf5#demo_x: episode: expected FILE.hdf5#demo_N" -- info 'demo.hdf5#demo_x'

section robomimic_depth_frames_mismatch
if in_section; then
  fresh
  robomimic_demo "$tmp/w/demo.hdf5" "del demo['obs/agentview_depth']; demo['obs/agentview_depth'] = np.full((3, 48, 64, 1), 0.6, np.float32)"
fi
expect_bad_input --in "$tmp/w" "a robomimic demo with 4 images but 3 depth frames" "demo.hdf5: data/demo_0/obs/agentview_depth: expected the shape of data/demo_0/obs/agentview_image, found 3x48x64" -- \
  info 'demo.hdf5#demo_0'

# ---- Other per-frame tables ---------------------------------------------------------------------------------------

section actions_nan
if in_section; then fresh_pick; sed -i '5s/,[^,]*$/,nan/' "$tmp/w/ep/actions.csv"; fi
expect_bad_input --in "$tmp/w" "an actions.csv value that is nan" "ep/actions.csv: line 5: expected finite values, found nan" -- \
  windows ep --tracks ep/gt_tracks.h5 -o windows.h5 --num-points 8

section states_nan
if in_section; then
  fresh; copy_scenes
  (cd "$tmp/w" && "$p4d" simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o states.csv >/dev/null 2>&1)
  sed -i '2s/^\([^,]*\),[^,]*/\1,nan/' "$tmp/w/states.csv"
fi
expect_bad_input --in "$tmp/w" "a states.csv row with a NaN position" "states.csv: line 2: expected finite numbers, found NaN or inf" -- \
  simulate render scenes/tabletop_pick.xml states.csv -o render --max-frames 2 --width 32 --height 24

section batch_manifest_duplicate_key
if in_section; then fresh; printf 'path,key\nep,k1\nep,k1\n' >"$tmp/w/m.csv"; fi
expect_bad_input --in "$tmp/w" "a batch manifest with key k1 twice" "m.csv: key: expected one entry per key, found 'k1' twice" -- batch m.csv -o out

# ---- Writers: output paths ----------------------------------------------------------------------------------------

section output_name_too_long
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "an output name of 260 bytes (NAME_MAX is 255)" "-o: expected names of at most 255 bytes per folder or file, found one of 260" -- \
  lift ep --frame 0 -o "$(printf 'a%.0s' $(seq 256)).ply"

section output_name_250
# Not bad input: a 250-byte name is a valid name; the temporary name (.tmp.HOST.PID) must not push it past NAME_MAX.
# (Its default summary name, 259 bytes, would: the summary goes elsewhere.)
if in_section; then fresh; fi
must bash -c 'cd "$1" && "$2" lift ep --frame 0 -o "$3" --summary s.json >/dev/null 2>&1' _ "$tmp/w" "$p4d" \
  "$(printf 'b%.0s' $(seq 246)).ply"
check "lift -o a 250-byte name writes it" test -s "$tmp/w/$(printf 'b%.0s' $(seq 246)).ply"

section output_readonly_folder
# A folder the user cannot write in (as root, whom permissions do not stop, a link to read-only /sys).
if in_section; then
  fresh
  if [ "$(id -u)" -eq 0 ]; then ln -s /sys "$tmp/w/ro"; else mkdir "$tmp/w/ro" && chmod 555 "$tmp/w/ro"; fi
fi
expect_bad_input --in "$tmp/w" "lift -o inside a read-only folder (checked before lifting, says why)" "ro/cloud.ply: -o: expected an output in a writable folder, found '" -- \
  lift ep --frame 0 -o ro/cloud.ply

section lift_output_symlink_loop
if in_section; then fresh; ln -s cloud.ply "$tmp/w/cloud.ply"; fi
expect_bad_input --in "$tmp/w" "lift -o naming a symlink to itself" "cloud.ply: -o: expected an output file in a folder, found '" -- \
  lift ep --frame 0 -o cloud.ply

section segment_output_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "segment -o naming the episode's rig.yaml" "ep/rig.yaml: -o: expected an output folder" -- segment ep -o ep/rig.yaml

section segment_output_in_image_folder
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "segment -o inside a camera's rgb folder" "ep/cam0/rgb/seg: -o: expected an output folder outside the input's image folders, found inside 'ep/cam0/rgb'" -- \
  segment ep -o ep/cam0/rgb/seg

section gt_static_summary_folder_missing
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "gt static --summary in a missing folder (no tracks left)" "nodir/s.json: --summary: expected an output file in an existing folder, found no folder '" -- \
  gt static ep -o gt.h5 --summary nodir/s.json

section track_output_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "track -o naming the episode's rig.yaml" "ep/rig.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  track ep -o ep/rig.yaml --num-points 16

section track_output_queries
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "track -o naming its --queries file" "ep/gt_tracks.h5: -o: expected an output path that is not one of the command's inputs" -- \
  track ep --queries ep/gt_tracks.h5 -o ep/gt_tracks.h5

section track_output_query_pixels
if in_section; then fresh; printf 'camera,frame,u,v\ncam0,0,160,120\n' >"$tmp/w/q.csv"; fi
expect_bad_input --in "$tmp/w" "track -o naming its --query-pixels file" "q.csv: -o: expected an output path that is not one of the command's inputs" -- \
  track ep --query-pixels q.csv -o q.csv

section lift_summary_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "lift --summary naming the episode's rig.yaml" "ep/rig.yaml: --summary: expected an output path that is not one of the command's inputs" -- \
  lift ep --frame 0 -o cloud.ply --summary ep/rig.yaml

section eval_summary_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "eval --summary naming its ground truth" "ep/gt_tracks.h5: --summary: expected an output path that is not one of the command's inputs" -- \
  eval --gt ep/gt_tracks.h5 --baseline static --summary ep/gt_tracks.h5

section view_output_input
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "view -o naming the episode's rig.yaml" "ep/rig.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  view ep ep/gt_tracks.h5 -o ep/rig.yaml

section target_output_input
if in_section; then fresh; printf 'format_version: 1\ntype: chessboard\nrows: 6\ncols: 9\nsquare_size_m: 0.025\n' >"$tmp/w/board.yaml"; fi
expect_bad_input --in "$tmp/w" "target -o naming the target file" "board.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  target board.yaml -o board.yaml

section simulate_script_output_input
if in_section; then fresh; copy_scenes; fi
expect_bad_input --in "$tmp/w" "simulate script -o naming the motion script" "scenes/tabletop_pick_motion.yaml: -o: expected an output path that is not one of the command's inputs" -- \
  simulate script scenes/tabletop_pick.xml scenes/tabletop_pick_motion.yaml -o scenes/tabletop_pick_motion.yaml

section batch_output_episode
if in_section; then fresh; printf 'path,key\nep,k1\n' >"$tmp/w/m.csv"; fi
expect_bad_input --in "$tmp/w" "batch -o naming an entry's episode" "-o: expected an output path that is not one of the command's inputs" -- batch m.csv -o ep

# ---- Failures leave no output -------------------------------------------------------------------------------------

section lift_summary_folder_missing
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "lift --summary in a missing folder (no cloud.ply left)" "nodir/s.json: --summary: expected an output file in an existing folder, found no folder '" -- \
  lift ep --frame 0 -o cloud.ply --summary nodir/s.json

section track_summary_folder_missing
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "track --summary in a missing folder (no tracks.h5 left)" "nodir/s.json: --summary: expected an output file in an existing folder, found no folder '" -- \
  track ep -o tracks.h5 --num-points 16 --summary nodir/s.json

section segment_summary_folder_missing
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "segment --summary in a missing folder (no masks left)" "nodir/s.json: --summary: expected an output file in an existing folder, found no folder '" -- \
  segment ep -o seg --summary nodir/s.json

section view_summary_folder_missing
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "view --summary in a missing folder (no view.html left)" "nodir/s.json: --summary: expected an output file in an existing folder, found no folder '" -- \
  view ep ep/gt_tracks.h5 -o view.html --summary nodir/s.json

section lift_summary_is_folder
if in_section; then fresh; mkdir "$tmp/w/sdir"; fi
expect_bad_input --in "$tmp/w" "lift --summary naming a folder (checked before lifting)" "sdir: --summary: expected an output file, found an existing folder" -- \
  lift ep --frame 0 -o cloud.ply --summary sdir

section annotate_missing_query_file
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "annotate --query-pixels naming no file (no folder holding only .p4d_annotate)" "nope.csv: file: expected a readable file, found no such file" -- \
  annotate ep -o out --query-pixels nope.csv

section annotate_bad_query_camera
if in_section; then fresh; printf 'camera,frame,u,v\ncam9,0,1,1\n' >"$tmp/w/q.csv"; fi
expect_bad_input --in "$tmp/w" "annotate with a query in camera cam9 (no folder left)" "q.csv: query 1: camera: expected a camera of the episode's rig, found 'cam9'" -- \
  annotate ep -o out --query-pixels q.csv

section annotate_masks_episode_without_masks
if in_section; then fresh; rm -rf "$tmp/w/ep/cam0/mask" "$tmp/w/ep/cam1/mask"; fi
expect_bad_input --in "$tmp/w" "annotate --masks episode on an episode without masks (no folder left)" "ep: mask: expected masks for every camera (--masks episode), found cameras without masks" -- \
  annotate ep -o out --masks episode

# ---- Counts in messages -------------------------------------------------------------------------------------------

section train_tracks_count
if in_section; then fresh_pick; cp "$tmp/w/ep/gt_tracks.h5" "$tmp/w/a.h5"; cp "$tmp/w/ep/gt_tracks.h5" "$tmp/w/b.h5"; fi
expect_bad_input --in "$tmp/w" "train with 2 tracks files for 1 episode (no '1 files')" "train: --tracks: expected 1 file (one per episode), found 2" -- \
  train ep --tracks a.h5 b.h5 -o run --steps 1

section windows_tracks_count
if in_section; then fresh_pick; cp "$tmp/w/ep/gt_tracks.h5" "$tmp/w/a.h5"; fi
expect_bad_input --in "$tmp/w" "windows with 2 tracks files for 1 episode (names p4d windows, not train)" "windows: --tracks: expected 1 file (one per episode), found 2" -- \
  windows ep --tracks a.h5 a.h5 -o windows.h5

section train_tracks_file_path
if in_section; then fresh_pick; cp -r "$tmp/w/ep" "$tmp/w/ep2"; cp "$tmp/w/ep/gt_tracks.h5" "$tmp/w/a.h5"; fi
expect_bad_input --in "$tmp/w" "train --tracks-file with a path outside the episodes and 2 episodes" \
  "--tracks-file: ./a.h5: expected a file name inside each episode (a path of its own only with one episode" -- \
  train ep ep2 --tracks-file ./a.h5 -o run --steps 1
expect_bad_input --in "$tmp/w" "train --tracks-file naming a path that exists nowhere" \
  "--tracks-file: no/gt.h5: expected a file inside ep or a path to a tracks file, found no such file" -- \
  train ep --tracks-file no/gt.h5 -o run --steps 1

# ---- Failed writers leave nothing behind (issue 28) ------------------------------------------------------------

# disk_mode: how a full file system is made here: "tmpfs" (a small tmpfs mounted in a private mount namespace, which
# goes with the command: nothing to unmount), else "ulimit" (a file size limit: writes past it fail with EFBIG;
# SIGXFSZ ignored so that the write fails instead of killing the process), else "none".
disk_mode() {
  mkdir -p "$tmp/probe_mount"
  if unshare -m bash -c 'mount -t tmpfs -o size=64k tmpfs "$1"' _ "$tmp/probe_mount" 2>/dev/null; then
    echo tmpfs
  elif (ulimit -f 64) 2>/dev/null; then
    echo ulimit
  else
    echo none
  fi
  rmdir "$tmp/probe_mount"
}
disk=${P4D_TEST_DISK:-$(disk_mode)}  # P4D_TEST_DISK=ulimit tries the other way where a tmpfs works
disk_reason() { if [ "$disk" = tmpfs ]; then echo "No space left on device"; else echo "File too large"; fi; }
# full_disk_case NAME KB MESSAGE REASON -- ARGS...: p4d ARGS in the work folder with small/ (holding an earlier
# file, notes.txt: one 4 kB page) a file system of KB kilobytes (disk_mode); exit 2, one error line with MESSAGE (and
# the system's reason when REASON is "reason"), nothing else on stderr, small/ and the rest of the work folder as they
# were.
full_disk_case() {
  local name=$1 kb=$2 message=$3 reason=$4
  shift 5
  in_section || return 0
  if [ "$disk" = none ]; then
    skip_unavailable "$name" "neither a tmpfs nor a file size limit can be made here"
    return 0
  fi
  mkdir -p "$tmp/w/small"
  local before after rc
  before=$(folder_state "$tmp/w")
  local script='
    cd "$1" && kb=$2 mode=$3 p4d=$4 out=$5 && shift 5
    if [ "$mode" = tmpfs ]; then mount -t tmpfs -o size="${kb}k" tmpfs small || exit 97; fi
    echo earlier >small/notes.txt
    listing() { (cd small && find . -print0 | sort -z | xargs -0 md5sum 2>/dev/null; find . | sort); }
    listing >"$out.before"
    if [ "$mode" = tmpfs ]; then
      "$p4d" "$@" >/dev/null 2>"$out.err"
    else
      (trap "" XFSZ; ulimit -f "$kb"; exec "$p4d" "$@") >/dev/null 2>"$out.err"
    fi
    rc=$?
    listing >"$out.after"
    [ "$mode" = tmpfs ] || rm small/notes.txt
    exit $rc'
  if [ "$disk" = tmpfs ]; then
    unshare -m bash -c "$script" _ "$tmp/w" "$kb" "$disk" "$p4d" "$tmp/disk" "$@"
  else
    bash -c "$script" _ "$tmp/w" "$kb" "$disk" "$p4d" "$tmp/disk" "$@"
  fi
  rc=$?
  after=$(folder_state "$tmp/w")
  cp "$tmp/disk.err" "$tmp/err"
  check "$name ($disk): exit 2" test "$rc" -eq 2
  local fragments=("$message")
  [ "$reason" = reason ] && fragments+=("$(disk_reason)")
  local problems
  problems=$(error_line_problems "$tmp/err" "${fragments[@]}")
  check "$name ($disk): one error line, nothing else on stderr (${fragments[*]}) $problems" test -z "$problems"
  check "$name ($disk): small/ as it was" cmp -s "$tmp/disk.before" "$tmp/disk.after"
  check "$name ($disk): the work folder as it was" test "$before" = "$after"
}

section viz_later_frame_truncated
if in_section; then
  fresh
  head -c 1000 "$tmp/w/ep/cam0/rgb/000008.png" >"$tmp/w/cut" && mv "$tmp/w/cut" "$tmp/w/ep/cam0/rgb/000008.png"
  mkdir "$tmp/w/viz" && echo earlier >"$tmp/w/viz/notes.txt"
fi
expect_bad_input --in "$tmp/w" "viz into a new folder, a later colour frame truncated (no folder, video or still left)" \
  "ep/cam0/rgb/000008.png: image: expected a decodable PNG or JPEG, found a truncated file (1000 bytes" -- \
  viz ep ep/gt_tracks.h5 -o new_viz
expect_bad_input --in "$tmp/w" "viz into a folder with an earlier file, a later colour frame truncated (the folder as it was)" \
  "ep/cam0/rgb/000008.png: image: expected a decodable PNG or JPEG, found a truncated file (1000 bytes" -- \
  viz ep ep/gt_tracks.h5 -o viz

section viz_full_disk
if in_section; then fresh; fi
full_disk_case "viz into a 100 kB file system" 100 "small/viz/" reason -- viz ep ep/gt_tracks.h5 -o small/viz
# (OpenCV's video writer reports no error: the video is read back, and the message says what it found.)
full_disk_case "viz without stills into a 100 kB file system (the video cut short)" 100 \
  "small/viz/cam0." "" -- viz ep ep/gt_tracks.h5 -o small/viz --num-stills 0

section track_full_disk_tracks
if in_section; then fresh; fi
full_disk_case "track -o on a 16 kB file system (the tracks file's own write fails; HDF5 prints nothing)" 16 \
  "small/t.h5: output: expected a writable file, found" reason -- track ep -o small/t.h5

section track_full_disk_summary
# A file system just large enough for the tracks file: the summary after it fails, and the tracks file goes too.
if in_section; then
  fresh
  (cd "$tmp/w" && "$p4d" track ep -o probe.h5 >/dev/null 2>&1)
  page_kb=4
  tracks_kb=$(( ($(stat -c %s "$tmp/w/probe.h5") + 4095) / 4096 * page_kb + page_kb ))  # and notes.txt
  rm -f "$tmp/w/probe.h5" "$tmp/w/probe.summary.json"
fi
if [ "$disk" = tmpfs ]; then
  full_disk_case "track -o on a file system the tracks file fills (the summary fails; no tracks file left)" \
    "${tracks_kb:-0}" "small/t.summary.json: output: expected a writable file, found" reason -- track ep -o small/t.h5
else
  skip_unavailable "track -o on a file system the tracks file fills" \
    "needs a tmpfs (a file size limit fails the larger file first)"
fi

section info_depth_frames_negative
if in_section; then fresh; fi
expect_bad_input --in "$tmp/w" "info --depth-frames -3" "info: --depth-frames: expected a number of frames >= 0 (0 = all), found -3" -- \
  info ep --depth-frames -3

section jpeg_corrupt_scan
# Not bad input: a JPEG with 400 (seeded) random bytes inside its entropy-coded data (end marker intact) is decoded as
# libjpeg repairs it, and counted in the summary; libjpeg prints nothing (docs/formats.md).
if in_section; then
  fresh_pick
  "$python" - "$tmp/w/ep/front/rgb/000003.jpg" <<'PY'
import random, sys
data = bytearray(open(sys.argv[1], "rb").read())
sos = data.index(b"\xff\xda")
start = sos + 2 + (data[sos + 2] << 8 | data[sos + 3])
at = start + (len(data) - 2 - start) // 2
r = random.Random(13)
data[at:at + 400] = bytes(r.randrange(256) for _ in range(400))
open(sys.argv[1], "wb").write(bytes(data))
PY
fi
must bash -c 'cd "$1" && "$2" lift ep --frame 3 -o cloud.ply >/dev/null 2>"$3"' _ "$tmp/w" "$p4d" "$tmp/err"
check "a JPEG with corrupt scan data: libjpeg prints nothing" bash -c '! grep -q "^Corrupt JPEG" "$1"' _ "$tmp/err"
check "a JPEG with corrupt scan data: counted in the summary" "$python" -c "
import json, sys
c = json.load(open(sys.argv[1]))['corrupt_jpeg_frames']
assert c['files'] == 1 and c['first'] == 'ep/front/rgb/000003.jpg: Corrupt JPEG data: premature end of data segment', c
" "$tmp/w/cloud.summary.json"

# The tracks file edit of the sections below: frame numbers 100..111 instead of 0..11.
plus_100="f['frame_numbers'][...] = f['frame_numbers'][...] + 100"

section eval_flow_frames_not_in_episode
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "$plus_100"; fi
expect_bad_input --in "$tmp/w" "the flow baseline from 12-frame ground truth of frames 100..111 on an episode of frames 0..11" \
  "ep/bad.h5: frame_numbers: expected the frame numbers of episode ep (0..11), found 100..111" -- \
  eval --gt ep/bad.h5 --baseline flow --episode ep

section eval_moving_frames_not_posed
if in_section; then fresh; moving_cam0; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "$plus_100"; fi
expect_bad_input --in "$tmp/w" "eval of ground truth of frames 100..111 in a moving camera posed for 0..11" \
  "ep/bad.h5: frame_numbers: expected frames camera 'cam0' of ep/rig.yaml has poses for, found frame 100" -- \
  eval --gt ep/bad.h5 --baseline static

section view_tracks_frames_not_in_episode
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "$plus_100"; fi
expect_bad_input --in "$tmp/w" "the viewer of tracks of frames 100..111 on an episode of frames 0..11" \
  "ep/bad.h5: frame_numbers: expected the frame numbers of episode ep (0..11), found 100..111" -- \
  view ep ep/bad.h5 -o view.html

section track_queries_frames_not_in_episode
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/q.h5" "$plus_100"; fi
expect_bad_input --in "$tmp/w" "track --queries of frames 100..111 on an episode of frames 0..11" \
  "q.h5: frame_numbers: expected the frame numbers of episode ep (0..11), found 100..111" -- \
  track ep --queries q.h5 -o t.h5

section export_fixed_camera_frames_not_in_episode
# Not bad input: a fixed camera has the same pose at every frame, so the npz does not depend on the frame numbers
# (docs/formats.md); the export of tracks of frames 100..111 in it is written.
if in_section; then fresh; tracks_edit "$tmp/w/ep/gt_tracks.h5" "$tmp/w/ep/bad.h5" "$plus_100"; fi
must bash -c 'cd "$1" && "$2" export ep/bad.h5 --camera cam0 --rig ep/rig.yaml -o t.npz >/dev/null 2>&1' \
  _ "$tmp/w" "$p4d"
check "tracks of frames 100..111 exported in a fixed camera" test -s "$tmp/w/t.npz"


# ---- ROS 2 recordings (tests/make_bag2.py writes them with the messages of a tests/make_bag.py bag) ----
ros2_recording() {  # ros2_recording NAME MAKE_BAG_OPTIONS... -- MAKE_BAG2_OPTIONS...: $tmp/w/NAME from the sample
  local name=$1 bag_opts=() ; shift
  while [ $# -gt 0 ] && [ "$1" != -- ]; do bag_opts+=("$1"); shift; done
  shift
  "$python" "$root/tests/make_bag.py" "$root/samples/synthetic_tabletop" "$tmp/$name.bag" --cameras 1 "${bag_opts[@]}" &&
    "$python" "$root/tests/make_bag2.py" "$tmp/$name.bag" "$tmp/w/$name" "$@"
}

section rosbag2_truncated_chunk
if in_section; then fresh; ros2_recording rec -- --compression zstd --damage truncate-chunk; fi
expect_bad_input --in "$tmp/w" "a ROS 2 MCAP chunk whose zstd records are cut short" \
  "rec/rec_0.mcap: chunk 2 (byte " -- \
  import rosbag rec -o out
check "a ROS 2 MCAP chunk whose zstd records are cut short: the message names its topics and the zstd error" grep -qF \
  "; topics /cam0/color/image_raw, /cam0/aligned_depth_to_color/image_raw): zstd records: expected a complete zstd frame" \
  "$tmp/err"

section rosbag2_crc_mismatch
if in_section; then fresh; ros2_recording rec -- --damage crc; fi
expect_bad_input --in "$tmp/w" "a ROS 2 MCAP chunk whose records differ from its CRC" \
  "rec/rec_0.mcap: chunk 2 (byte " -- \
  import rosbag rec -o out
check "a ROS 2 MCAP chunk whose records differ from its CRC: the message names its topics and both CRCs" grep -qE \
  "; topics /cam0/color/image_raw, /cam0/aligned_depth_to_color/image_raw\): uncompressed_crc: expected 0x[0-9a-f]{8} \(the chunk's\), found 0x[0-9a-f]{8}" \
  "$tmp/err"

section rosbag2_unknown_schema
if in_section; then fresh; ros2_recording rec -- --damage schema; fi
expect_bad_input --in "$tmp/w" "a ROS 2 MCAP channel whose schema the file lacks" \
  "rec/rec_0.mcap: /cam0/color/image_raw: expected a channel whose schema 99 is in the file, found no schema 99" -- \
  import rosbag rec -o out

section rosbag2_missing_camera_info
if in_section; then fresh; ros2_recording rec --omit /cam0/color/camera_info -- --storage sqlite3; fi
expect_bad_input --in "$tmp/w" "a ROS 2 recording without the colour camera_info" \
  "rec/rec_0.db3: /cam0/color/camera_info: expected a sensor_msgs/CameraInfo of /cam0/color/image_raw, found none" -- \
  import rosbag rec -o out

section rosbag2_db3_no_topics_table
if in_section; then fresh; ros2_recording rec -- --storage sqlite3 --damage no-topics-table; fi
expect_bad_input --in "$tmp/w" "a ROS 2 .db3 without its topics table" \
  "rec/rec_0.db3: table topics: expected a rosbag2 .db3 file (tables topics and messages), found no topics table" -- \
  import rosbag2 rec -o out

finish
