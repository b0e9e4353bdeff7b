"""Incremental stages: what an obstacle change touches, and per-pivot blocked fibers kept across changes.

Every stage set is built from rows "which of K orientations of a link from this pivot meet the
obstacles" (``ObstacleGeometry.blocked_orientations``), the expensive part of a stage. A row is
the OR over obstacles of each obstacle's own row (an orientation is blocked when the link meets
some obstacle, and each obstacle is offset on its own), and it depends on an obstacle only when
that obstacle, offset by the cache's ``grow``, comes within the link's length of the pivot. So
``BlockedRows`` keeps the rows computed so far for one (link, pivot set, offset, sampling), and an
obstacle change updates only the rows of pivots within reach of it:

- an obstacle added can only block more: its own rows are ORed into the known affected rows;
- an obstacle removed can only free: the known affected rows are forgotten and recomputed against
  the remaining obstacles when a stage needs them again.

A moved obstacle is a removal and an addition. Rows not within reach of any changed obstacle are
exactly what a rebuild would compute, so the stage sets built from the cache equal a rebuild's
(test/stages/test_incremental_equivalence.py checks it bit for bit).
"""
from __future__ import annotations

import time
from collections import Counter

import numpy as np

from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.core.scene import Circle, Obstacle
from fibration_ros.stages.workspace import Lattice

# the reach test compares float distances: a row this close to the bound counts as affected
REACH_MARGIN = 1e-6
# rows are computed in chunks of pivots, the first of FIRST_CHUNK, each next one sized from the
# last one's wall time towards CHUNK_SECONDS (s): where a stop may come (``BlockedRows._fill``)
FIRST_CHUNK = 32
CHUNK_SECONDS = 0.05


def obstacle_changes(old: tuple[Obstacle, ...], new: tuple[Obstacle, ...]) -> tuple[list, list]:
    """(added, removed) between two obstacle tuples, as multisets (order does not matter)."""
    before, after = Counter(old), Counter(new)
    return list((after - before).elements()), list((before - after).elements())


def bounding_disk(obstacle: Obstacle) -> tuple[np.ndarray, float]:
    """A disk holding the obstacle: a circle itself, a polygon's shell around its vertex mean."""
    if isinstance(obstacle, Circle):
        return np.asarray(obstacle.center, dtype=float), float(obstacle.radius)
    shell = np.asarray(obstacle.shell, dtype=float)
    centre = shell.mean(axis=0)
    return centre, float(np.linalg.norm(shell - centre, axis=1).max())


def next_chunk(size: int, seconds: float) -> int:
    """The next chunk's size after one of ``size`` rows took ``seconds``: towards CHUNK_SECONDS
    a chunk, at most doubling or halving (never below FIRST_CHUNK)."""
    return max(FIRST_CHUNK, int(np.clip(size * CHUNK_SECONDS / max(seconds, 1e-4), size // 2, 2 * size)))


def obstacles_within_reach(obstacles, pivots: np.ndarray, length: float, grow: float,
                           disks: tuple[np.ndarray, np.ndarray] | None = None) -> tuple:
    """The obstacles that can block a row of ``pivots``: a link of this length from a pivot
    stays in the disk of that radius about it, and the offset obstacle within ``grow`` (if
    positive) of the obstacle; one whose bounding disk is farther than both from the pivots'
    bounding box (so from every pivot) blocks none of their orientations in any of
    ``blocked_orientations``' modes (it finds arcs only for edges and disks that meet the
    link's disk), so its rows are empty and the OR over obstacles is the same without it.
    Compiling it (an erosion, for the conservative offsets, 1.2 s for a 4096-point star)
    was most of a far-cluttered scene's stage cost. ``disks``: the obstacles' bounding disks
    (centres, radii) when known (``bounding_disks``)."""
    obstacles = tuple(obstacles)
    if not len(pivots) or not obstacles:
        return obstacles
    low, high = pivots.min(axis=0), pivots.max(axis=0)
    reach = length + max(grow, 0.0) + REACH_MARGIN
    centres, radii = bounding_disks(obstacles) if disks is None else disks
    gap = np.maximum(np.maximum(low - centres, centres - high), 0.0)   # each centre to the box
    near = np.hypot(gap[:, 0], gap[:, 1]) - radii <= reach
    return tuple(o for o, kept in zip(obstacles, near) if kept)


def bounding_disks(obstacles: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(centres (N, 2), radii (N,)) of the obstacles' bounding disks."""
    disks = [bounding_disk(o) for o in obstacles]
    return (np.array([c for c, _ in disks], dtype=float).reshape(-1, 2),
            np.array([r for _, r in disks], dtype=float))


class BlockedRows:
    """Blocked orientations of one link from a fixed set of candidate pivots, computed on demand.

    ``pivots`` are every pivot this cache may be asked about: an (N, 2) array (the elbow positions
    of the base grid) or a Lattice (its cell centres, flat index row * size + col, computed when
    needed: a fine lattice has millions). Rows are bit-packed, ``known`` says which are current.
    ``blocked_orientations`` keyword arguments (``phase``, ``arc_margin``) are fixed per cache.
    """

    def __init__(self, pivots, length: float, samples: int, grow: float, **options):
        if isinstance(pivots, Lattice):
            self._lattice, count = pivots, pivots.size * pivots.size
        else:
            self._lattice, self._points = None, np.asarray(pivots, dtype=float).reshape(-1, 2)
            count = len(self._points)
        self.length, self.samples, self.grow, self.options = length, samples, grow, options
        self.known = np.zeros(count, dtype=bool)
        self._packed = np.zeros((count, (samples + 7) // 8), dtype=np.uint8)
        self.computed_rows = 0   # rows computed against the obstacles so far (a work counter)
        self._disks = None        # the last obstacles' bounding disks (``_bounding_disks``)

    def pivots(self, index: np.ndarray) -> np.ndarray:
        if self._lattice is None:
            return self._points[index]
        rows, cols = np.divmod(index, self._lattice.size)
        return self._lattice.centers(rows, cols)

    def _fill(self, obstacles, index: np.ndarray, stop: TerminationCondition, keep) -> None:
        """Compute the rows of pivots ``index`` against ``obstacles`` chunk by chunk, handing each
        chunk's rows to ``keep(chunk, rows)`` (``chunk``: a slice of ``index``) as it is done (a chunk's rows are whole: what a stop
        leaves behind is correct), the termination condition asked before each chunk. Chunks
        grow or shrink towards CHUNK_SECONDS each, so a stop comes at most about that late
        whatever a row costs (its pairs with the obstacles' edges differ by orders of magnitude
        between scenes); the rows do not depend on the chunks."""
        pivots = self.pivots(index)
        geometry = ObstacleGeometry(self.within_reach(obstacles, pivots), self.grow, stop)
        begin, size = 0, FIRST_CHUNK
        while begin < len(index):
            if stop():
                raise Terminated(f"stopped after {begin} of {len(index)} pivots' blocked orientations")
            began = time.perf_counter()
            chunk = slice(begin, begin + size)
            keep(chunk, geometry.blocked_orientations(pivots[chunk], self.length, self.samples, **self.options))
            self.computed_rows += len(index[chunk])
            begin += size
            size = next_chunk(size, time.perf_counter() - began)

    def _compute(self, obstacles, index: np.ndarray) -> np.ndarray:
        """(len(index), K) the rows of pivots ``index`` against ``obstacles``, not kept."""
        blocked = np.zeros((len(index), self.samples), dtype=bool)

        def keep(chunk: slice, rows: np.ndarray) -> None:
            blocked[chunk] = rows
        self._fill(obstacles, index, never, keep)
        return blocked

    def within_reach(self, obstacles, pivots: np.ndarray) -> tuple:
        """``obstacles_within_reach`` of this cache's link and offset (the bounding disks kept
        while the same obstacles come)."""
        obstacles = tuple(obstacles)
        return obstacles_within_reach(obstacles, pivots, self.length, self.grow, self._bounding_disks(obstacles))

    def _bounding_disks(self, obstacles: tuple) -> tuple[np.ndarray, np.ndarray]:
        """(centres, radii) of the obstacles' bounding disks, kept while the same tuple comes
        (every lift of a scene passes the scene's own: 2,597 circles cost 0.2 s a call)."""
        if self._disks is None or self._disks[0] is not obstacles:
            self._disks = (obstacles, *bounding_disks(obstacles))
        return self._disks[1], self._disks[2]

    def rows(self, obstacles, index: np.ndarray, stop: TerminationCondition = never) -> np.ndarray:
        """(len(index), K) bool: the rows of pivots ``index`` against ``obstacles`` (the scene's
        current obstacles: the cache must have been told every change since it was filled).
        ``stop``: asked between chunks of rows (core/termination); rows finished before it
        said stop stay in the cache, the others are computed when next asked."""
        index = np.asarray(index, dtype=np.int64)
        missing = np.unique(index[~self.known[index]])
        if len(missing):
            def keep(chunk: slice, rows: np.ndarray) -> None:
                self._packed[missing[chunk]] = np.packbits(rows, axis=1)
                self.known[missing[chunk]] = True
            self._fill(obstacles, missing, stop, keep)
        return np.unpackbits(self._packed[index], axis=1, count=self.samples).astype(bool)

    def affected(self, obstacle: Obstacle) -> np.ndarray:
        """Indices of known rows the obstacle can change: its bounding disk, offset by ``grow``,
        within the link's length of the pivot (a superset of the rows that really change)."""
        centre, radius = bounding_disk(obstacle)
        reach = self.length + radius + max(self.grow, 0.0) + REACH_MARGIN
        known = np.nonzero(self.known)[0]
        distance = np.linalg.norm(self.pivots(known) - centre, axis=1)
        return known[distance <= reach]

    def update(self, added, removed) -> int:
        """Apply an obstacle change; returns how many known rows it touched."""
        touched = 0
        for obstacle in removed:
            # removing can only free orientations: forget the rows, recomputed when next needed
            index = self.affected(obstacle)
            self.known[index] = False
            touched += len(index)
        for obstacle in added:
            # adding can only block more: OR in the new obstacle's own rows
            index = self.affected(obstacle)
            index = index[self.known[index]]   # rows forgotten above are recomputed in full later
            if len(index):
                new = self._compute((obstacle,), index)
                old = np.unpackbits(self._packed[index], axis=1, count=self.samples).astype(bool)
                self._packed[index] = np.packbits(old | new, axis=1)
            touched += len(index)
        return touched
