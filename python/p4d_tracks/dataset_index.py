"""The dataset index `p4d batch` writes (OUT/index.json): which episodes were annotated and where their tracks are."""
import json
import os
from typing import List, Tuple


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
