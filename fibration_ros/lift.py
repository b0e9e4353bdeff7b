"""Lift: the reduced path's configurations -> a dense, unwrapped n-joint trajectory.

The search already carries a full configuration per reduced node (the branch-consistent 2R part
and the redundant angles it reached them with) and builds each one by adding a joint step to its
parent's, so the angles are continuous: no 2 pi jumps to unwrap. Densifying only inserts points
on the straight motions the search certified.
"""
from __future__ import annotations

import math

import numpy as np


def densify(path: list[np.ndarray], max_joint_step: float) -> np.ndarray:
    """Insert points so no joint moves more than ``max_joint_step`` between consecutive points."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return path.copy()
    pieces = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        count = max(1, math.ceil(np.abs(b - a).max() / max_joint_step))
        fractions = np.arange(1, count + 1)[:, None] / count
        pieces.append(a + fractions * (b - a))
    return np.vstack(pieces)
