"""Readers of P4D tracks files and of the Pri4R training windows.

Needs only Debian's python3-numpy and python3-h5py; `TrackWindowDataset` (a torch Dataset) and `PointTrackHead` /
`masked_l1` (the point-track head and its loss as torch modules, for your own policy) need python3-torch.
The windows are the same, bit for bit, as the ones `p4d train` trains on (docs/training.md); each carries its
episode and frame index, so existing PyTorch training code (openpi, OpenVLA-OFT, LeRobot) can join the point
tracks to its own samples.
"""
from .dataset_index import episode_index_of_key, read_index, tracks_by_episode
from .tracks import Tracks, read_tracks
from .windows import EpisodeWindows, PointWindows, WindowOptions, read_frame_table, select_track_ids, SplitMix64

__all__ = ["read_index", "tracks_by_episode", "episode_index_of_key", "PointWindows", "PointTrackJoin", "Tracks", "read_tracks", "EpisodeWindows", "WindowOptions", "read_frame_table", "select_track_ids",
           "SplitMix64", "TrackWindowDataset", "PointTrackHead", "masked_l1"]


def __getattr__(name):
    # Imported lazily so that the readers work without torch.
    if name == "TrackWindowDataset":
        from .torch_dataset import TrackWindowDataset
        return TrackWindowDataset
    if name in ("PointTrackHead", "masked_l1"):
        from . import head
        return getattr(head, name)
    if name == "PointTrackJoin":
        from .join import PointTrackJoin
        return PointTrackJoin
    raise AttributeError(name)
