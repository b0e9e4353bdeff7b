"""Fiber lift: R_mR x S^1 -> R_(m+1)R, keeping the start's connected component, checking only link m+1.

Link m+1's collision depends only on its pivot (a position in R_mR) and its absolute orientation,
so earlier links are never re-checked. The lift works on the product of R_mR's lattice cells and
K orientation bins of link m+1:

1. A (pivot cell, orientation bin) pair is dropped only if the link is blocked for every pivot in
   the closed cell and every orientation in the closed bin, which holds when the link from the
   cell centre at the bin centre meets the obstacles eroded by (cell half-diagonal + link length x
   bin half-width).
2. Of the pairs kept, only the start's component survives: face adjacency in the lattice,
   neighbouring bins with wrap-around on the fiber. R_(m+1)R is the projection of that component
   (tip = pivot + l (cos, sin)(orientation), grown by the same uncertainty), labelled by the det J
   branch its pivots carry: branches are labels, not components, since det J changes sign
   continuously along a motion.

Why this is sound (the paper's "lifting preserves connectivity"). Invariant for stage m: every
closed lattice cell that contains the tip of link m of some configuration reachable from the start
(by a continuous collision-free motion of links 1..m) is in R_mR. It holds for R_2R (the base
stage's component, see base_stage). Take a continuous collision-free motion of links 1..m+1 from
the start. It projects to a continuous path t -> (p(t), phi(t)) of (tip of link m, absolute
orientation of link m+1) in the plane x S^1. Links 1..m move without collision along it, so by the
invariant every closed cell around p(t) is in R_mR; link m+1 is free at (p(t), phi(t)), so no
closed (cell, bin) pair around that point is dropped (step 1 drops a pair only when all of it is
blocked). Where the path crosses from one pair to another it passes through a point common to
both -- a face, an edge or a corner of the 3-D grid -- and every closed pair around that point is
kept; the pairs around one point are face-connected among themselves, so the path never leaves the
face-connected component of the pair the start lies in. The projection of that component, grown
by the positional uncertainty of a pair's tips, therefore holds every closed cell around a
reachable tip of link m+1: the invariant for stage m+1.

The start pair's own cell and bin hold the start configuration, which is free (checked exactly
before any stage), so they are kept unless rounding says otherwise. When they are not, the lift
claims nothing: the stage is marked not ``certifiable`` (and so is every stage lifted from it) and
projects all kept pairs, as a guide for the search only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fibration_ros.stages.base_stage import ARC_MARGIN
from fibration_ros.core.geometry import TWO_PI
from fibration_ros.stages.incremental import BlockedRows
from fibration_ros.stages.pair_components import pair_components
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.stages.workspace import Lattice, LazyRepresentatives, Representatives, StageWorkspace

# face adjacency in (row, col, bin): the six face neighbours of a box
_FACES = ndimage.generate_binary_structure(3, 1)


@dataclass
class LiftStats:
    """The work one lift did (pivots, orientations, free pairs, link checks)."""

    pivots: int
    orientations: int
    free_pairs: int
    link_checks: int


def orientation_bin(phi: float, samples: int) -> int:
    """The fiber bin holding orientation phi (bin k is [-pi + k step, -pi + (k+1) step])."""
    return int(((phi + math.pi) % TWO_PI) // (TWO_PI / samples)) % samples


def fiber_components(kept: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Face-connected components of a (rows, cols, K) boolean array whose last axis is a circle.

    ndimage.label finds the components of the box; labels that meet across the fiber seam (bin 0
    against bin K-1) are merged as a graph problem. Returns (labels, root, count): the component
    of a box is root[labels[box]] (0 = not kept), so callers gather only the boxes they need.
    """
    labels, count = ndimage.label(kept, structure=_FACES)
    if count == 0 or kept.shape[2] < 2:
        return labels, np.arange(count + 1), count
    pairs = np.stack([labels[:, :, 0].ravel(), labels[:, :, -1].ravel()], axis=1)
    pairs = pairs[(pairs[:, 0] > 0) & (pairs[:, 1] > 0)]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count + 1, count + 1))
    merged_count, merged = connected_components(graph, directed=False)
    root = merged + 1
    root[0] = 0   # label 0 (not kept) has no edges: a component of its own, counted out below
    return labels, root, merged_count - 1


@dataclass
class LiftPairs:
    """The (pivot cell, orientation bin) pairs of one lift: the pivot cells (rows, cols) of R_mR,
    which of their K bins are kept (not certainly blocked: step 1 above), the link's length and
    the positional uncertainty of a pair's tip (cell half-diagonal + length x bin half-width)."""

    lattice: Lattice
    rows: np.ndarray
    cols: np.ndarray
    kept: np.ndarray   # (P, K) bool
    length: float
    uncertainty: float

    @property
    def samples(self) -> int:
        return self.kept.shape[1]

    @property
    def box(self) -> tuple[int, int, int, int]:
        """(low row, low col, high row, high col) of the pivots: the product volume's extent
        (early stages cover little of the lattice)."""
        if not len(self.rows):
            return 0, 0, -1, -1
        return int(self.rows.min()), int(self.cols.min()), int(self.rows.max()), int(self.cols.max())

    def volume(self, values: np.ndarray) -> np.ndarray:
        """(rows, cols, K) of the box with each pivot's (K,) ``values`` in place, False elsewhere."""
        low_row, low_col, high_row, high_col = self.box
        volume = np.zeros((high_row - low_row + 1, high_col - low_col + 1, self.samples), dtype=bool)
        volume[self.rows - low_row, self.cols - low_col] = values
        return volume


def lift_pairs(scene: Scene, previous: StageWorkspace, samples: int, caches: dict | None = None,
               stop: TerminationCondition = never) -> LiftPairs:
    """The pairs over R_mR's cells (m = previous.stage), with link m+1's certainly blocked bins
    dropped (``caches``: BlockedRows per (lattice, samples, link) kept across obstacle changes;
    ``stop`` asked between chunks of the rows: Terminated keeps only the finished rows)."""
    length = scene.arm.link_lengths[previous.stage]
    lattice = previous.lattice
    rows, cols = np.nonzero(previous.mask)
    uncertainty = lattice.cell / math.sqrt(2.0) + length * math.pi / samples
    kept = ~_blocked_rows(caches, lattice, length, samples, scene.arm.link_radius - uncertainty).rows(
        scene.obstacles, rows * lattice.size + cols, stop)
    return LiftPairs(lattice, rows, cols, kept, length, uncertainty)


def start_component(pairs: LiftPairs, start_pair: tuple[tuple[int, int], int]) -> tuple[np.ndarray, int, bool]:
    """(the start pair's component as (P, K) bool, how many components the kept pairs form,
    whether the start pair is kept). When it is not (rounding), every kept pair is returned.
    Through the pivots (``pair_components``) where most keep every bin, else over the volume."""
    components = pair_components(pairs.rows, pairs.cols, pairs.kept)
    if components is not None:
        (start_row, start_col), start_bin = start_pair
        at = np.flatnonzero((pairs.rows == start_row) & (pairs.cols == start_col))
        start_label = components.of(int(at[0]), start_bin) if len(at) else -1
        if start_label < 0 or components.count <= 1:
            return pairs.kept, components.count, start_label >= 0
        return components.mask(start_label), components.count, True
    low_row, low_col, _, _ = pairs.box
    volume = pairs.volume(pairs.kept)
    labels, root, count = fiber_components(volume)
    (start_row, start_col), start_bin = start_pair
    inside = 0 <= start_row - low_row < volume.shape[0] and 0 <= start_col - low_col < volume.shape[1]
    start_label = int(root[labels[start_row - low_row, start_col - low_col, start_bin]]) if inside else 0
    if not start_label or count <= 1:
        return pairs.kept, int(count), bool(start_label)   # one component holds every kept pair
    in_start = root == start_label
    parts = np.nonzero(in_start)[0]
    # compare on the box (fast) and gather only the pivots' rows
    kept_volume = labels == parts[0] if len(parts) == 1 else in_start[labels]
    return kept_volume[pairs.rows - low_row, pairs.cols - low_col], int(count), True


class Projection:
    """The tips of a lift's pairs: the tip from a cell centre lands in the cell shifted by
    round(offset / cell) (exactly: the centre sits half a cell from the cell's corner), so
    projecting is K shifted ORs of masks, on the window of the pivots' box grown by the link."""

    def __init__(self, pairs: LiftPairs, kept: np.ndarray):
        self.pairs, lattice, samples = pairs, pairs.lattice, pairs.samples
        self.phi = -math.pi + (np.arange(samples) + 0.5) * TWO_PI / samples
        self.shift_rows = np.floor(0.5 + pairs.length * np.cos(self.phi) / lattice.cell).astype(int)
        self.shift_cols = np.floor(0.5 + pairs.length * np.sin(self.phi) / lattice.cell).astype(int)
        self.pad = int(math.ceil(pairs.length / lattice.cell)) + 1
        low_row, low_col, high_row, high_col = pairs.box
        self.box = (slice(low_row, high_row + 1), slice(low_col, high_col + 1))
        # bin-major, so each bin's slice is contiguous
        self.kept_by_bin = np.zeros((samples, high_row - low_row + 1, high_col - low_col + 1), dtype=bool)
        self.kept_by_bin[:, pairs.rows - low_row, pairs.cols - low_col] = kept.T
        self.window = (low_row - self.pad, low_col - self.pad)   # lattice cell of the window's first cell

    def tips(self, elbow_up: np.ndarray, elbow_down: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The lattice masks of cells within the uncertainty of a kept pair's tip, for the pairs
        whose pivot cell is in ``elbow_up`` and in ``elbow_down``: both branches in one pass of
        the K shifted ORs (bit 1 and bit 2 of each landing cell)."""
        height, width = self.kept_by_bin.shape[1:]
        pad = self.pad
        landed = np.zeros((height + 2 * pad, width + 2 * pad), dtype=np.uint8)
        branch = (elbow_up[self.box].astype(np.uint8) | (elbow_down[self.box].astype(np.uint8) << 1))
        for k in range(len(self.phi)):
            r, c = pad + self.shift_rows[k], pad + self.shift_cols[k]
            landed[r:r + height, c:c + width] |= self.kept_by_bin[k] * branch
        lattice = self.pairs.lattice
        return tuple(lattice.mark_window((landed & bit) != 0, self.window, self.pairs.uncertainty) for bit in (1, 2))

    def representatives(self, previous: StageWorkspace) -> Representatives:
        return _representatives(previous, self.pairs.rows, self.pairs.cols, self.kept_by_bin, self.phi,
                                self.shift_rows, self.shift_cols, self.pad, self.box)


def lift(scene: Scene, previous: StageWorkspace, samples: int,
         start_pair: tuple[tuple[int, int], int], caches: dict | None = None,
         stop: TerminationCondition = never) -> tuple[StageWorkspace, LiftStats]:
    """Lift R_mR (previous, m = previous.stage) by link m+1; keep the component of ``start_pair``
    ((row, col) of the start's tip of link m, bin of the start's link m+1) and project it.
    ``caches``: BlockedRows per (lattice, samples, link) kept across obstacle changes. ``stop``:
    the termination condition, asked between chunks of the link's rows and before the components
    and the projection (Terminated: nothing is kept of the lift but its finished rows)."""
    pairs = lift_pairs(scene, previous, samples, caches, stop)
    _check(stop, previous.stage + 1, "its components")
    kept, count, start_kept = start_component(pairs, start_pair)
    _check(stop, previous.stage + 1, "its projection")
    projection = Projection(pairs, kept)
    up, down = projection.tips(previous.elbow_up, previous.elbow_down)
    stage = StageWorkspace(previous.stage + 1, pairs.lattice, up, down,
                           certifiable=previous.certifiable and start_kept).clip(scene)
    stage.set_fiber_component((pairs.rows, pairs.cols, kept) if start_kept else None)
    # from the kept component when the walk back first asks (no component: now, from the pairs)
    lattice, length, uncertainty = pairs.lattice, pairs.length, pairs.uncertainty   # not the pairs: memory
    stage.representatives = (LazyRepresentatives(lambda: _component_representatives(
        stage, previous, lattice, length, uncertainty)) if start_kept else projection.representatives(previous))
    free_pairs = int(np.count_nonzero(pairs.kept))
    stage.evidence = {"components": count, "component_cells": int(np.count_nonzero(kept.any(axis=1))),
                      "component_pairs": free_pairs if kept is pairs.kept else int(np.count_nonzero(kept)),
                      "free_pairs": free_pairs, "start_pair_kept": start_kept}
    return stage, LiftStats(len(pairs.rows), samples, free_pairs, len(pairs.rows) * samples)


def _check(stop: TerminationCondition, stage: int, step: str) -> None:
    if stop():
        raise Terminated(f"stopped lifting to R_{stage}R before {step}")


def _component_representatives(stage: StageWorkspace, previous: StageWorkspace, lattice: Lattice, length: float,
                               uncertainty: float) -> Representatives:
    """The representatives of a lift, from its kept component (the pairs they land from)."""
    component = stage.fiber_component
    rows, cols = np.nonzero(component.any(axis=2))
    held = LiftPairs(lattice, rows, cols, component[rows, cols], length, uncertainty)
    return Projection(held, held.kept).representatives(previous)


def _blocked_rows(caches: dict | None, lattice, length: float, samples: int, grow: float) -> BlockedRows:
    """Link m+1's rows over every cell centre of the lattice (a fresh cache without ``caches``)."""
    key = ("lift", lattice, samples, length, grow)
    if caches is None or key not in caches:
        rows = BlockedRows(lattice, length, samples, grow, arc_margin=ARC_MARGIN)
        if caches is None:
            return rows
        caches[key] = rows
    return caches[key]


def _representatives(previous: StageWorkspace, rows, cols, kept_by_bin, phi, shift_rows, shift_cols,
                     pad, box) -> Representatives:
    """Each landing cell keeps the (pivot cell, orientation) of one kept pair that lands in it
    (on the landing window of the pivots' ``box``, like the projection)."""
    size = previous.lattice.size
    height, width = kept_by_bin.shape[1:]
    top, left = box[0].start - pad, box[1].start - pad
    pivot = np.full((height, width), -1, dtype=np.int64)
    pivot[rows - box[0].start, cols - box[1].start] = rows * size + cols
    parent = np.full((height + 2 * pad, width + 2 * pad), -1, dtype=np.int64)
    orientation = np.zeros(parent.shape)
    for k in range(len(phi)):
        r, c = pad + shift_rows[k], pad + shift_cols[k]
        here = kept_by_bin[k]
        parent[r:r + height, c:c + width][here] = pivot[here]
        orientation[r:r + height, c:c + width][here] = phi[k]
    # samples landing beyond the lattice have no cell to represent
    inner_rows = slice(max(0, -top), min(parent.shape[0], size - top))
    inner_cols = slice(max(0, -left), min(parent.shape[1], size - left))
    full_parent = np.full((size, size), -1, dtype=np.int64)
    full_orientation = np.zeros((size, size))
    placed = (slice(top + inner_rows.start, top + inner_rows.stop), slice(left + inner_cols.start, left + inner_cols.stop))
    full_parent[placed] = parent[inner_rows, inner_cols]
    full_orientation[placed] = orientation[inner_rows, inner_cols]
    return Representatives(full_parent, full_orientation, previous, None)
