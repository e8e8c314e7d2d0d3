"""Pri4R's point windows joined to the samples of another dataset (needs python3-torch).

Any dataset whose items carry an episode index and a frame index — LeRobot's `episode_index` / `frame_index`, a
robomimic loader's demo number and step — gets, per item, the point part of the window at that frame: P_t
[N_p, 3], the ΔP targets [H, N_p, 3] and their mask [H, N_p] (p4d_tracks.windows), from the tracks of that episode.
The tracks are keyed by episode index: a `p4d batch` index (OUT/index.json, each entry's index from its key,
demo_12 -> 12) or a dict {episode index: tracks file, or (gathered file, group)}; frames are matched by the tracks'
frame_numbers (0 … T-1 for robomimic demos and for episodes numbered from 0).
"""
from typing import Dict, Optional, Tuple, Union

import torch
from torch.utils.data import Dataset

from .dataset_index import tracks_by_episode
from .windows import PointWindows, WindowOptions

TracksOf = Dict[int, Union[str, Tuple[str, Optional[str]]]]


class PointTrackJoin(Dataset):
    """`dataset`'s items (dicts) with three more entries, `<prefix>points`, `<prefix>targets`, `<prefix>target_mask`
    (float32 tensors). `tracks`: a p4d batch index path or a TracksOf dict. An item whose episode has no tracks, or
    whose frame the tracks lack, raises KeyError naming them."""

    def __init__(self, dataset, tracks: Union[str, TracksOf], options: Optional[WindowOptions] = None,
                 episode_key: str = "episode_index", frame_key: str = "frame_index", prefix: str = "track_"):
        self.dataset = dataset
        self.tracks: TracksOf = tracks_by_episode(tracks) if isinstance(tracks, str) else dict(tracks)
        self.options = options or WindowOptions()
        self.episode_key, self.frame_key, self.prefix = episode_key, frame_key, prefix
        self._windows: Dict[int, PointWindows] = {}

    def __len__(self) -> int:
        return len(self.dataset)

    def windows(self, episode: int) -> PointWindows:
        """The point windows of one episode (read once, then cached)."""
        if episode not in self._windows:
            if episode not in self.tracks:
                raise KeyError(f"episode {episode}: expected tracks for it, found none")
            source = self.tracks[episode]
            path, group = (source, None) if isinstance(source, str) else source
            self._windows[episode] = PointWindows(path, self.options, group)
        return self._windows[episode]

    def __getitem__(self, i: int) -> dict:
        item = dict(self.dataset[i])
        episode, frame = int(item[self.episode_key]), int(item[self.frame_key])
        windows = self.windows(episode)
        window = windows[windows.index_of_frame(frame)]
        for name, value in window.items():
            item[self.prefix + name] = torch.from_numpy(value)
        return item
