"""Densify: the reduced path's configurations -> a dense, unwrapped n-joint trajectory.

The search already carries a full configuration per reduced node (the branch-consistent 2R part
and the redundant angles it reached them with) and builds each one by adding a joint step to its
parent's, so the angles are continuous: no 2 pi jumps to unwrap. Densifying only inserts points
on the straight motions the search certified.
"""
from __future__ import annotations

import numpy as np


def densify(path, max_joint_step: float) -> np.ndarray:
    """Insert points so no joint moves more than ``max_joint_step`` between consecutive points
    (the given points are kept exactly, every added one lies on its straight motion)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return path.copy()
    counts = np.maximum(1, np.ceil(np.abs(np.diff(path, axis=0)).max(axis=1) / max_joint_step)).astype(int)
    motion = np.repeat(np.arange(len(counts)), counts)
    fraction = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)) / np.repeat(counts, counts)
    points = path[motion] + fraction[:, None] * (path[motion + 1] - path[motion])
    return np.vstack([points, path[-1:]])
