"""Tracks files (docs/formats.md, "Tracks file"): N points x T frames in world metres with visibility."""
from dataclasses import dataclass, field
from typing import List, Optional

import h5py
import numpy as np

LABELS = {0: "unknown", 1: "background", 2: "robot", 3: "object"}


@dataclass
class Tracks:
    points: np.ndarray          # [T, N, 3] float32, world metres
    visible: np.ndarray         # [T, N] bool
    query_frame: np.ndarray     # [N] int32
    label: np.ndarray           # [N] uint8 (LABELS)
    frame_numbers: np.ndarray   # [T] int64 episode frame numbers
    timestamps_s: Optional[np.ndarray] = None
    camera_names: List[str] = field(default_factory=list)
    visible_per_camera: Optional[np.ndarray] = None  # [C, T, N] bool
    attrs: dict = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return self.points.shape[0]

    @property
    def num_points(self) -> int:
        return self.points.shape[1]


def read_tracks(path: str, group: Optional[str] = None) -> Tracks:
    """Reads and checks a tracks file (or `group` of a gathered one, e.g. "data/demo_0"); raises ValueError naming
    the file, dataset, frame and point on bad values."""
    with h5py.File(path, "r") as root:
        if group is not None and group not in root:
            raise ValueError(f"{path}: {group}: expected a group of tracks, found none")
        f = root[group] if group is not None else root
        if group is not None:
            path = f"{path}: {group}"
        for name in ("points", "visible", "query_frame", "label"):
            if name not in f:
                raise ValueError(f"{path}: {name}: expected a dataset, found none")
        points = f["points"][()]
        if points.ndim != 3 or points.shape[2] != 3:
            raise ValueError(f"{path}: points: expected shape [T, N, 3], found {list(points.shape)}")
        bad = ~np.isfinite(points)
        if bad.any():
            t, n, _ = np.argwhere(bad)[0]
            raise ValueError(f"{path}: points: expected finite coordinates, found {points[t, n]} at frame {t}, "
                             f"point {n}")
        T, N = points.shape[:2]
        visible = f["visible"][()].astype(bool)
        frame_numbers = f["frame_numbers"][()] if "frame_numbers" in f else np.arange(T, dtype=np.int64)
        tracks = Tracks(points=points.astype(np.float32), visible=visible, query_frame=f["query_frame"][()],
                        label=f["label"][()], frame_numbers=frame_numbers,
                        timestamps_s=f["timestamps_s"][()] if "timestamps_s" in f else None,
                        attrs={k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()})
        if "visible_per_camera" in f:
            tracks.visible_per_camera = f["visible_per_camera"][()].astype(bool)
            names = f["visible_per_camera"].attrs["camera_names"]
            tracks.camera_names = [n.decode() if isinstance(n, bytes) else str(n) for n in names]
        if visible.shape != (T, N):
            raise ValueError(f"{path}: visible: expected shape [{T}, {N}], found {list(visible.shape)}")
        return tracks
