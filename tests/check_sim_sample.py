"""Checks the ground truth of the bundled MuJoCo samples, read with python/p4d_tracks (Debian's python3-h5py).

Usage: python3 tests/check_sim_sample.py SAMPLE_FOLDER KIND
KIND: tabletop_pick (the cube is carried away and hidden behind the crate from the front camera),
      drawer_open (the drawer slides 0.15 m along -x), apriltag_board (the board moves; the floor does not).
Also: compare A.h5 B.h5 — the arrays of two tracks files are identical.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from p4d_tracks import read_tracks  # noqa: E402

ROBOT, OBJECT, BACKGROUND = 2, 3, 1


def load(path):
    """The arrays of a tracks file, through the project's one Python reader (python/p4d_tracks)."""
    tracks = read_tracks(path)
    arrays = {k: getattr(tracks, k) for k in ("points", "visible", "visible_per_camera", "label", "query_frame")}
    return arrays, tracks.camera_names


if sys.argv[1] == "compare":
    a, _ = load(sys.argv[2])
    b, _ = load(sys.argv[3])
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    print("identical arrays")
    sys.exit(0)

folder, kind = sys.argv[1], sys.argv[2]
t, names = load(folder + "/gt_tracks.h5")
points, label, per_camera = t["points"], t["label"], t["visible_per_camera"]
T, N, _ = points.shape
motion = np.linalg.norm(points - points[0], axis=2).max(axis=0)  # per point, metres
static = label == BACKGROUND
assert motion[static].max() < 1e-6, "background points move"
assert (t["query_frame"] == 0).all()
if kind == "tabletop_pick":
    assert (label == ROBOT).sum() == 410 and (label == OBJECT).sum() == 307, np.bincount(label)
    cube = (label == OBJECT) & (motion > 0.3)  # the cube's points; the crate's do not move
    crate = (label == OBJECT) & (motion < 1e-6)
    assert cube.sum() > 20 and crate.sum() > 50, (cube.sum(), crate.sum())
    assert motion[cube].min() > 0.35 and motion[cube].max() < 0.5, (motion[cube].min(), motion[cube].max())
    front, right = names.index("front"), names.index("right")
    seen_front_start = per_camera[front, 0, cube].mean()
    seen_front_end = per_camera[front, -1, cube].mean()
    seen_right_end = per_camera[right, -1, cube].mean()
    assert seen_front_start > 0.2, seen_front_start
    assert seen_front_end == 0.0, seen_front_end  # hidden behind the crate
    assert seen_right_end > 0.2, seen_right_end   # but seen by another camera
    print(f"cube seen by front {seen_front_start:.2f} -> {seen_front_end:.2f}, by right at the end {seen_right_end:.2f}")
elif kind == "drawer_open":
    moving = (label == OBJECT) & (motion > 1e-6)
    shift = points[-1, moving] - points[0, moving]
    assert np.allclose(shift, [-0.15, 0, 0], atol=1e-5), shift[:3]
    print(f"{moving.sum()} drawer points slid {shift[:, 0].mean():.4f} m")
elif kind == "apriltag_board":
    board = label == OBJECT
    assert board.sum() == 256 and motion[board].min() > 0.01
    seen = per_camera[:, :, board].mean(axis=(1, 2))
    assert (seen > 0.3).all(), seen  # the board faces all three cameras
    print("board points seen per camera " + " ".join(f"{s:.2f}" for s in seen))
else:
    raise SystemExit("unknown kind " + kind)
