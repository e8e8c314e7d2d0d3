"""Checks that a P4D tracks file reads with plain h5py + numpy (Debian's python3-h5py), as users' training code does:
the file format's own check, so it reads the file without python/p4d_tracks (which every other test uses).

Usage: python3 tests/check_tracks_h5.py TRACKS.h5
"""
import sys

import h5py
import numpy as np

path = sys.argv[1]
with h5py.File(path, "r") as f:
    assert f.attrs["format_version"] == 1, f.attrs["format_version"]
    points = f["points"][()]
    visible = f["visible"][()]
    T, N, three = points.shape
    assert three == 3 and points.dtype == np.float32, (points.shape, points.dtype)
    assert visible.shape == (T, N) and visible.dtype == np.uint8, (visible.shape, visible.dtype)
    assert f["query_frame"].shape == (N,) and f["query_frame"].dtype == np.int32
    assert f["label"].shape == (N,) and set(np.unique(f["label"][()])) <= {0, 1, 2, 3}
    assert np.isfinite(points).all()
    if "visible_per_camera" in f:
        per_camera = f["visible_per_camera"][()]
        names = [n.decode() if isinstance(n, bytes) else n for n in f["visible_per_camera"].attrs["camera_names"]]
        assert per_camera.shape == (len(names), T, N), (per_camera.shape, names)
        assert (per_camera.any(axis=0) == visible.astype(bool)).all(), "visible != any camera"
    for key in ("tool_version", "command_line", "options_json", "rig_yaml"):
        assert isinstance(f.attrs[key], str), key
    # A static background point (label 1) does not move; the box (label 3) does.
    labels = f["label"][()]
    motion = np.linalg.norm(points[-1] - points[0], axis=1)
    if (labels == 1).any():
        assert motion[labels == 1].max() < 1e-6, motion[labels == 1].max()
    if (labels == 3).any() and T > 1:
        assert motion[labels == 3].min() > 0.01, motion[labels == 3].min()
print(f"{path}: {T} frames x {N} tracks, {visible.mean() * 100:.1f} % visible")
