"""Face-connected components of a lift's kept (pivot cell, orientation bin) pairs, found through
its pivots rather than over the whole product volume.

Most pivots of a lift keep every bin (no obstacle within the link's reach of them): such a
pivot's column of pairs is connected along the fiber, and it is joined to a neighbouring pivot
(4-adjacent cells) at every bin both keep. So the full columns' components are the 2-D
components of the full pivots, and only the pairs of the partly kept pivots need the 3-D
treatment: each is a node, joined to its neighbours along the fiber (wrapping round), to the
same bin of a partly kept neighbouring pivot when that keeps it, and to the component of a full
neighbouring pivot. The components are exactly those of the volume (``fiber_lift.fiber_components``
on it), at the cost of the partly kept pivots' pairs instead of the volume's.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

# the volume labeller is the faster one when more than this share of the pivots is partly kept
PARTLY_KEPT_SHARE = 0.25


def _neighbours(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """(E, 2) pivot index pairs of 4-adjacent pivot cells (each pair once)."""
    low_row, low_col = rows.min(), cols.min()
    where = np.full((rows.max() - low_row + 3, cols.max() - low_col + 3), -1, dtype=np.int64)
    r, c = rows - low_row + 1, cols - low_col + 1
    where[r, c] = np.arange(len(rows))
    pairs = [np.stack([np.arange(len(rows)), where[r + 1, c]], axis=1),
             np.stack([np.arange(len(rows)), where[r, c + 1]], axis=1)]
    pairs = np.concatenate(pairs)
    return pairs[pairs[:, 1] >= 0]


class PairComponents:
    """The components of a lift's kept pairs: ``of_full[p]`` the component of full pivot p's
    column (-1 when p is not full), ``of_partly`` the (partly kept pivots, K) components of
    their pairs (-1 where not kept) for the pivots ``partly``, and ``count`` in all."""

    def __init__(self, of_full: np.ndarray, partly: np.ndarray, of_partly: np.ndarray, count: int):
        self.of_full, self.partly, self.of_partly, self.count = of_full, partly, of_partly, count

    def of(self, pivot: int, orientation_bin: int) -> int:
        """The component of one pair (-1 when it is not kept)."""
        if self.of_full[pivot] >= 0:
            return int(self.of_full[pivot])
        where = np.flatnonzero(self.partly == pivot)
        return int(self.of_partly[where[0], orientation_bin]) if len(where) else -1

    def mask(self, component: int) -> np.ndarray:
        """(P, K) bool: the pairs of ``component``."""
        mask = np.zeros((len(self.of_full), self.of_partly.shape[1]), dtype=bool)
        mask[self.of_full == component] = True
        mask[self.partly] = self.of_partly == component
        return mask


def pair_components(rows: np.ndarray, cols: np.ndarray, kept: np.ndarray) -> PairComponents | None:
    """The components of the kept pairs of pivots (rows, cols), or None when too many pivots
    are partly kept for this to pay (use the volume's labels)."""
    pivots, samples = kept.shape
    counts = np.count_nonzero(kept, axis=1)
    full = counts == samples
    partly = np.flatnonzero((counts > 0) & ~full)
    if not pivots or len(partly) > PARTLY_KEPT_SHARE * pivots:
        return None
    grid_rows, grid_cols = rows - rows.min(), cols - cols.min()
    grid = np.zeros((grid_rows.max() + 1, grid_cols.max() + 1), dtype=bool)
    grid[grid_rows[full], grid_cols[full]] = True
    labels2d, full_count = ndimage.label(grid)
    full_node = np.where(full, labels2d[grid_rows, grid_cols] - 1, -1)
    # a partly kept pair's node: full_count + its pivot's place among the partly kept x K + bin
    place = np.full(pivots, -1, dtype=np.int64)
    place[partly] = np.arange(len(partly))
    edges = np.concatenate([_fiber_edges(kept, partly, full_count)]
                           + _pivot_edges(_neighbours(rows, cols), kept, full, full_node, place, full_count))
    total = full_count + len(partly) * samples
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(total, total))
    _, component = connected_components(graph, directed=False)
    of_full = np.where(full, component[np.maximum(full_node, 0)], -1)
    of_partly = np.where(kept[partly], component[full_count:].reshape(len(partly), samples), -1)
    used = np.concatenate([component[:full_count], of_partly[of_partly >= 0]])
    return PairComponents(of_full, partly, of_partly, len(np.unique(used)))


def _fiber_edges(kept, partly, offset: int) -> np.ndarray:
    """Neighbouring bins (wrapping round) of the partly kept pivots ``partly``, both kept."""
    samples = kept.shape[1]
    k = np.arange(samples)
    both = kept[partly][:, k] & kept[partly][:, (k + 1) % samples]
    place, bins = np.nonzero(both)
    node = offset + place * samples
    return np.stack([node + bins, node + (bins + 1) % samples], axis=1)


def _pivot_edges(neighbours, kept, full, full_node, place, offset: int) -> list[np.ndarray]:
    """Edges between neighbouring pivots: a partly kept one's kept pairs to a full one's
    component, and two partly kept ones at the bins both keep (full-full is in the 2-D labels)."""
    samples = kept.shape[1]
    a, b = neighbours[:, 0], neighbours[:, 1]
    partly = place >= 0
    edges = []
    for one, other in ((a, b), (b, a)):
        mixed = partly[one] & full[other]
        pivot, bins = np.nonzero(kept[one[mixed]])
        edges.append(np.stack([offset + place[one[mixed][pivot]] * samples + bins,
                               full_node[other[mixed][pivot]]], axis=1))
    both = partly[a] & partly[b]
    pivot, bins = np.nonzero(kept[a[both]] & kept[b[both]])
    edges.append(np.stack([offset + place[a[both][pivot]] * samples + bins,
                           offset + place[b[both][pivot]] * samples + bins], axis=1))
    return edges
