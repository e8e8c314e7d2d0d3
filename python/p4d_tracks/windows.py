"""The training windows of `p4d train` (docs/training.md), computed from a tracks file and its episode folder.

For window t of an episode with T frames: P_t [N_p, 3], targets [H, N_p, 3] with ΔP_τ = P_{τ+1} − P_τ for
τ = t … t+H−1 (horizon step k pairs with action a_{t+k}), target_mask [H, N_p], actions [H, A] (padded past the end
by repeating the last action) with action_mask [H], proprio [P]. Only 3D tracks: the 2D-projection ablation is in
the C++ trainer alone.
"""
import os
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from .tracks import read_tracks

_MASK = (1 << 64) - 1


class SplitMix64:
    """The generator of core/random.h (Steele, Lea, Flood 2014), so that seeded choices match the C++ ones."""

    def __init__(self, seed: int):
        self.state = seed & _MASK

    def next(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return z ^ (z >> 31)


def select_track_ids(candidates, num_points: int, seed: int) -> np.ndarray:
    """N_p track identities from ascending candidates: partial Fisher–Yates then sorted, or all plus repeats."""
    ids = [int(c) for c in candidates]
    n = len(ids)
    if n == 0:
        raise ValueError("no candidate tracks")
    random = SplitMix64(seed)
    if n >= num_points:
        for i in range(num_points):
            j = i + random.next() % (n - i)
            ids[i], ids[j] = ids[j], ids[i]
        return np.array(sorted(ids[:num_points]), dtype=np.int32)
    while len(ids) < num_points:
        ids.append(int(candidates[random.next() % n]))
    return np.array(ids, dtype=np.int32)


def read_frame_table(path: str, frame_numbers) -> np.ndarray:
    """actions.csv / proprio.csv: rows "frame, v_0, …" ('#' comments) -> float32 [T, D] in frame order."""
    row_of = {int(f): i for i, f in enumerate(frame_numbers)}
    table, width, seen = None, None, set()
    with open(path) as f:
        for number, line in enumerate(f, 1):
            line = line.split("#", 1)[0].replace(",", " ").split()
            if not line:
                continue
            frame_value, values = float(line[0]), [float(v) for v in line[1:]]
            if not np.isfinite(frame_value) or frame_value != int(frame_value):
                raise ValueError(f"{path}: line {number}: expected a frame number of the episode, found '{line[0]}'")
            frame = int(frame_value)
            if width is None:
                width = len(values)
                table = np.zeros((len(row_of), width), dtype=np.float32)
            elif len(values) != width:
                raise ValueError(f"{path}: line {number}: expected {width} values after the frame number, "
                                 f"found {len(values)}")
            if frame not in row_of:
                raise ValueError(f"{path}: line {number}: expected a frame number of the episode, found {frame}")
            if row_of[frame] in seen:
                raise ValueError(f"{path}: line {number}: expected one row per frame, found frame {frame} again")
            seen.add(row_of[frame])
            row = np.array(values, dtype=np.float64)
            if not np.all(np.isfinite(row)):
                raise ValueError(f"{path}: line {number}: expected finite values, found {row[~np.isfinite(row)][0]}")
            table[row_of[frame]] = row.astype(np.float32)
    if table is None:
        raise ValueError(f"{path}: rows: expected one row per frame, found none")
    missing = [int(f) for i, f in enumerate(frame_numbers) if i not in seen]
    if missing:  # as the C++ reader: a missing row is refused, never filled with zeros
        raise ValueError(f"{path}: rows: expected a row for every frame, found none for frame {missing[0]}")
    return table


@dataclass
class WindowOptions:
    num_points: int = 256         # N_p
    horizon: int = 8              # H
    seed: int = 0                 # seed of the track subset (p4d train --window-seed)
    point_set: str = "all"        # all, robot or scene
    target: str = "steps"         # steps or goal
    hidden_points: str = "auto"   # auto (count when the file's hidden_positions is "exact"), count or mask


class PointWindows:
    """The point part of the windows of one tracks file: for frame index t, P_t, ΔP targets and their mask (the
    module docstring), without the episode's actions. `tracks` is a path (or a Tracks), `group` a group of a
    gathered file (`data/demo_N` in the OUT/<file>/tracks.h5 of a p4d batch over a robomimic file)."""

    def __init__(self, tracks, options: Optional[WindowOptions] = None, group: Optional[str] = None,
                 name: Optional[str] = None):
        o = self.options = options or WindowOptions()
        self.name = name or (tracks if isinstance(tracks, str) else "tracks")
        tracks = read_tracks(tracks, group) if isinstance(tracks, str) else tracks
        T = tracks.num_frames
        if T < o.horizon + 1:
            raise ValueError(f"{self.name}: points: expected at least horizon + 1 = {o.horizon + 1} frames, found {T}")
        label = tracks.label
        if o.point_set == "robot":
            keep = label == 2
        elif o.point_set == "scene":
            keep = label != 2
        elif o.point_set == "all":
            keep = np.ones_like(label, dtype=bool)
        else:
            raise ValueError(f"WindowOptions.point_set = {o.point_set} (must be all, robot or scene)")
        self.track_ids = select_track_ids(np.flatnonzero(keep), o.num_points, o.seed)
        self.labels = label[self.track_ids]
        self.points = tracks.points[:, self.track_ids]                      # [T, N_p, 3]
        if o.hidden_points not in ("auto", "count", "mask"):
            raise ValueError(f"WindowOptions.hidden_points = {o.hidden_points} (must be auto, count or mask)")
        self.hidden_points_counted = o.hidden_points == "count" or \
            (o.hidden_points == "auto" and tracks.attrs.get("hidden_positions") == "exact")
        self.usable = np.ones(self.points.shape[:2], dtype=bool) if self.hidden_points_counted \
            else tracks.visible[:, self.track_ids]
        self.frame_numbers = tracks.frame_numbers
        self.num_frames = T
        self._index_of_frame = {int(f): i for i, f in enumerate(self.frame_numbers)}

    def __len__(self) -> int:
        return self.num_frames

    def index_of_frame(self, frame_number: int) -> int:
        """The frame index of an episode frame number; KeyError when the tracks do not have that frame."""
        if int(frame_number) not in self._index_of_frame:
            raise KeyError(f"{self.name}: frame_numbers: expected frame {int(frame_number)}, found none")
        return self._index_of_frame[int(frame_number)]

    def __getitem__(self, t: int) -> dict:
        if not 0 <= t < self.num_frames:
            raise IndexError(t)
        o, T, H = self.options, self.num_frames, self.options.horizon
        N = self.points.shape[1]
        targets = np.zeros((H, N, 3), dtype=np.float32)
        mask = np.zeros((H, N), dtype=np.float32)
        if o.target == "steps":
            for k in range(H):
                tau = t + k
                if tau + 1 >= T:
                    break
                counts = self.usable[tau] & self.usable[tau + 1]
                mask[k] = counts
                targets[k][counts] = self.points[tau + 1][counts] - self.points[tau][counts]
        else:
            end = min(t + H, T - 1)
            if end > t:
                counts = self.usable[t] & self.usable[end]
                mask[H - 1] = counts
                targets[H - 1][counts] = self.points[end][counts] - self.points[t][counts]
        return {"points": self.points[t].copy(), "targets": targets, "target_mask": mask}


@dataclass
class EpisodeWindows:
    """The windows of one episode. `episode` is the episode folder, `tracks_path` its tracks file."""
    episode: str
    tracks_path: Optional[str] = None
    options: WindowOptions = field(default_factory=WindowOptions)

    def __post_init__(self):
        self.tracks_path = self.tracks_path or os.path.join(self.episode, "tracks.h5")
        self.point_windows = PointWindows(self.tracks_path, self.options)
        self.track_ids = self.point_windows.track_ids
        self.labels = self.point_windows.labels
        self.points = self.point_windows.points
        self.frame_numbers = self.point_windows.frame_numbers
        self.num_frames = T = self.point_windows.num_frames
        self.actions = read_frame_table(os.path.join(self.episode, "actions.csv"), self.frame_numbers)
        proprio = os.path.join(self.episode, "proprio.csv")
        self.proprio = read_frame_table(proprio, self.frame_numbers) if os.path.exists(proprio) \
            else np.zeros((T, 0), dtype=np.float32)

    def __len__(self) -> int:
        return self.num_frames

    def __getitem__(self, t: int) -> dict:
        if not 0 <= t < self.num_frames:
            raise IndexError(t)
        T, H = self.num_frames, self.options.horizon
        steps = np.minimum(np.arange(t, t + H), T - 1)
        return {
            "episode": self.episode,
            "frame_index": t,
            "frame_number": int(self.frame_numbers[t]),
            **self.point_windows[t],
            "actions": self.actions[steps],
            "action_mask": (np.arange(t, t + H) < T).astype(np.float32),
            "proprio": self.proprio[t].copy(),
        }
