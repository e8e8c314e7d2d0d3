"""A torch Dataset over the track windows of several episodes (needs python3-torch)."""
from typing import List, Optional, Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from .windows import EpisodeWindows, WindowOptions


class TrackWindowDataset(Dataset):
    """Windows of every episode, episode-major then frame, as the C++ trainer indexes them.

    `episodes`: episode folders; `tracks`: their tracks files (default <episode>/tracks.h5). Items are dicts of
    tensors (points, targets, target_mask, actions, action_mask, proprio) plus episode (str), frame_index and
    frame_number (int), so a training pipeline can join them to its own samples of the same episode and frame.
    """

    def __init__(self, episodes: Sequence[str], tracks: Optional[Sequence[str]] = None,
                 options: Optional[WindowOptions] = None):
        options = options or WindowOptions()
        tracks = list(tracks) if tracks is not None else [None] * len(episodes)
        if len(tracks) != len(episodes):
            raise ValueError(f"tracks: expected {len(episodes)} files (one per episode), found {len(tracks)}")
        self.episodes: List[EpisodeWindows] = [EpisodeWindows(e, t, options) for e, t in zip(episodes, tracks)]
        self.index = [(e, t) for e, ep in enumerate(self.episodes) for t in range(len(ep))]

    @classmethod
    def from_index(cls, path: str, options: Optional[WindowOptions] = None) -> "TrackWindowDataset":
        """The finished entries of a `p4d batch` dataset index (OUT/index.json), as `p4d train` reads it."""
        from .dataset_index import read_index
        entries = read_index(path)
        return cls([e for e, _ in entries], [t for _, t in entries], options)

    def __len__(self) -> int:
        return len(self.index)

    def find(self, episode: str, frame_number: int) -> int:
        """The dataset index of an episode's frame (for joining with other datasets)."""
        for i, (e, t) in enumerate(self.index):
            if self.episodes[e].episode == episode and int(self.episodes[e].frame_numbers[t]) == frame_number:
                return i
        raise KeyError((episode, frame_number))

    def __getitem__(self, i: int) -> dict:
        e, t = self.index[i]
        item = self.episodes[e][t]
        return {k: torch.from_numpy(v) if isinstance(v, np.ndarray) else v for k, v in item.items()}
