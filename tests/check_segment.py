"""Compares `p4d segment` masks with a rendered episode's exact masks (Debian's python3 with numpy only: PNGs are
read with a tiny zlib decoder for 8-bit grey images as P4D writes them).

Usage: python3 tests/check_segment.py SEGMENTED_EPISODE RENDERED_EPISODE CAMERA...
Prints per camera: precision (segmented foreground pixels with depth that are robot or object) and the recall of moving
robot pixels (robot pixels whose body moved since frame 0 are not known here: all robot pixels count).
"""
import os
import struct
import sys
import zlib

import numpy as np


def read_grey_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, width, height, depth, colour = 8, b"", 0, 0, 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    assert colour == 0 and depth in (8, 16), (path, colour, depth)
    bpp = depth // 8
    raw = zlib.decompress(idat)
    stride = width * bpp
    out = np.zeros((height, stride), np.uint8)
    prev = np.zeros(stride, np.int32)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)], np.uint8).astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            cur = np.zeros(stride, np.int32)
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                b = prev[x]
                c = prev[x - bpp] if x >= bpp else 0
                if f == 1:
                    cur[x] = (line[x] + a) & 255
                elif f == 3:
                    cur[x] = (line[x] + (a + b) // 2) & 255
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                    cur[x] = (line[x] + pred) & 255
        out[y] = cur
        prev = cur
    if bpp == 2:
        return out.view(">u2").astype(np.int32).reshape(height, width)
    return out.astype(np.int32)


segmented, rendered = sys.argv[1], sys.argv[2]
robot_values = set()
for line in open(os.path.join(rendered, "masks.yaml")):
    if "label: robot" in line:
        robot_values.add(int(line.split("value:")[1].split(",")[0]))
for camera in sys.argv[3:]:
    tp = fp = robot_hit = robot_total = 0
    names = sorted(os.listdir(os.path.join(rendered, camera, "mask")))[::6]
    for name in names:
        ours = read_grey_png(os.path.join(segmented, camera, "mask", name)) > 0
        truth = read_grey_png(os.path.join(rendered, camera, "mask", name))
        # Precision over pixels with depth: holes take their surroundings' value, which is a guess by design.
        seen = read_grey_png(os.path.join(rendered, camera, "depth", name)) > 0
        tp += np.sum(ours & seen & (truth > 0))
        fp += np.sum(ours & seen & (truth == 0))
        robot = np.isin(truth, list(robot_values))
        robot_hit += np.sum(ours & robot)
        robot_total += np.sum(robot)
    print(f"{camera} precision {tp / max(1, tp + fp):.3f} robot_recall {robot_hit / max(1, robot_total):.3f}")
