"""The dataset index `p4d batch` writes (OUT/index.json): which episodes were annotated and where their tracks are."""
import json
import os
import re
from typing import Dict, List, Tuple


def read_index(path: str) -> List[Tuple[str, str]]:
    """(episode folder, tracks file) of every finished entry (status done or kept), in the index's order; the tracks
    paths are resolved against the index's folder, as `p4d train OUT/index.json` does."""
    with open(path) as f:
        index = json.load(f)
    if not isinstance(index.get("entries"), list):
        raise ValueError(f"{path}: entries: expected a p4d batch index's list of entries, found none")
    folder = os.path.dirname(os.path.abspath(path))
    finished = [(e["episode"], os.path.join(folder, e["tracks"])) for e in index["entries"]
                if e.get("status") in ("done", "kept")]
    if not finished:
        raise ValueError(f"{path}: entries: expected at least one finished entry, found none")
    return finished


def episode_index_of_key(key: str) -> int:
    """The episode index a batch entry's key stands for: the number its last part ends with (demo_12 -> 12,
    lift/demo_3 -> 3, episode_000012 -> 12). ValueError when it ends with none."""
    match = re.search(r"([0-9]+)$", key.rsplit("/", 1)[-1])
    if match is None:
        raise ValueError(f"key: expected a name ending with the episode index (demo_N, episode_N), found '{key}'")
    return int(match.group(1))


def tracks_by_episode(path: str) -> Dict[int, str]:
    """{episode index: tracks file} of the finished entries of a `p4d batch` index, the episode index taken from each
    entry's key (episode_index_of_key), the key LeRobot-style datasets (episode_index, frame_index) and robomimic
    (data/demo_N) use. ValueError naming the index when two entries give the same episode index."""
    with open(path) as f:
        index = json.load(f)
    folder = os.path.dirname(os.path.abspath(path))
    tracks: Dict[int, str] = {}
    for e in index.get("entries", []):
        if e.get("status") not in ("done", "kept"):
            continue
        episode = episode_index_of_key(e["key"])
        if episode in tracks:
            raise ValueError(f"{path}: entries: expected one entry per episode index, found {episode} twice")
        tracks[episode] = os.path.join(folder, e["tracks"])
    if not tracks:
        raise ValueError(f"{path}: entries: expected at least one finished entry, found none")
    return tracks
