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

Refinement (a chain one level finer, restricted to the coarser chain of the same start). Its
cells halve the coarser cells (the lattices nest: both extend two of their own cells beyond the
reach, so their borders differ by whole fine cells) and its bins split the coarser bins. Such a
lift keeps a fine pair only when (a) step 1 keeps it at the fine resolution and (b) its parent
pair (parent cell, parent bin) is in the coarser lift's component; its R_(m+1)R is then cut to
the cells whose parent cell the coarser R_(m+1)R holds. Both cuts keep the invariant: take the
path (p(t), phi(t)) above. By the coarser level's argument every closed coarse pair around a point
of it is in the coarser component; a closed fine pair around that point lies in the closed coarse
pair of its parent cell and parent bin, which therefore holds the point and is in the coarser
component, so (b) keeps every fine pair around the path and (a) keeps them as before. The path
stays in the fine component of the start's fine pair, whose projection holds every closed fine
cell around a reachable tip; such a cell's parent holds the tip too, so the cut by the coarser
R_(m+1)R (which holds every closed coarse cell around it) drops none of them. So a refined set
only ever drops what the coarser one allowed and what is certainly blocked at the finer
resolution, and the work of a refined lift stays inside the coarser component
(``allowed_children``, ``StageWorkspace.within``; base_stage's R_1R and R_2R are cut alike).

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
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.stages.workspace import Representatives, StageWorkspace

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


def lift(scene: Scene, previous: StageWorkspace, samples: int,
         start_pair: tuple[tuple[int, int], int], caches: dict | None = None,
         within: StageWorkspace | None = None, stop: TerminationCondition = never) -> tuple[StageWorkspace, LiftStats]:
    """Lift R_mR (previous, m = previous.stage) by link m+1; keep the component of ``start_pair``
    ((row, col) of the start's tip of link m, bin of the start's link m+1) and project it.
    ``caches``: BlockedRows per (lattice, samples, link) kept across obstacle changes.
    ``within``: R_(m+1)R of the same start one level coarser (a refinement): only the children
    of its fiber component's pairs are lifted (see ``allowed_children``). ``stop``: the
    termination condition, asked between chunks of the link's rows and before the components
    and the projection (Terminated: nothing is kept of the lift but its finished rows)."""
    m = previous.stage
    length = scene.arm.link_lengths[m]
    lattice = previous.lattice
    rows, cols = np.nonzero(previous.mask)
    allowed = None
    if within is not None and within.has_fiber_component:
        allowed = allowed_children(lattice, rows, cols, samples, within)
        pivoting = allowed.any(axis=1)   # a pivot with no allowed pair has nothing to lift
        rows, cols, allowed = rows[pivoting], cols[pivoting], allowed[pivoting]
    pivots = lattice.centers(rows, cols)
    pivot_radius = lattice.cell / math.sqrt(2.0)
    half_width = math.pi / samples
    uncertainty = pivot_radius + length * half_width
    free = ~_blocked_rows(caches, lattice, length, samples, scene.arm.link_radius - uncertainty).rows(
        scene.obstacles, rows * lattice.size + cols, stop)
    if allowed is not None:
        free &= allowed

    # the product restricted to the pivots' bounding box (early stages cover little of the lattice)
    low_row, low_col = (int(rows.min()), int(cols.min())) if len(rows) else (0, 0)
    high_row, high_col = (int(rows.max()), int(cols.max())) if len(rows) else (-1, -1)
    volume = np.zeros((high_row - low_row + 1, high_col - low_col + 1, samples), dtype=bool)
    volume[rows - low_row, cols - low_col] = free
    _check(stop, m + 1, "its components")
    labels, root, count = fiber_components(volume)
    (start_row, start_col), start_bin = start_pair
    inside = (0 <= start_row - low_row < volume.shape[0]) and (0 <= start_col - low_col < volume.shape[1])
    start_label = int(root[labels[start_row - low_row, start_col - low_col, start_bin]]) if inside else 0
    certifiable = previous.certifiable and start_label > 0
    if start_label and count > 1:
        # compare on the box (fast) and gather only the pivots' rows
        in_start = root == start_label
        parts = np.nonzero(in_start)[0]
        kept_volume = labels == parts[0] if len(parts) == 1 else in_start[labels]
        kept = kept_volume[rows - low_row, cols - low_col]
    else:
        kept = free   # one component holds every kept pair (or the start is lost: project them all)

    phi = -math.pi + (np.arange(samples) + 0.5) * TWO_PI / samples
    # The tip from a cell centre lands in the cell shifted by round(offset / cell) (exactly: the
    # centre sits half a cell from the cell's corner), so projecting is K shifted ORs of masks.
    # They run on the window of the pivots' box grown by the link (early stages, and chains
    # restricted to a coarser one, cover little of the lattice).
    shift_rows = np.floor(0.5 + length * np.cos(phi) / lattice.cell).astype(int)
    shift_cols = np.floor(0.5 + length * np.sin(phi) / lattice.cell).astype(int)
    pad = int(math.ceil(length / lattice.cell)) + 1
    box = (slice(low_row, high_row + 1), slice(low_col, high_col + 1))
    kept_by_bin = np.zeros((samples,) + volume.shape[:2], dtype=bool)
    kept_by_bin[:, rows - low_row, cols - low_col] = kept.T
    window = (low_row - pad, low_col - pad)   # lattice cell of the landing window's first cell

    def project(branch_mask: np.ndarray) -> np.ndarray:
        height, width = kept_by_bin.shape[1:]
        landed = np.zeros((height + 2 * pad, width + 2 * pad), dtype=bool)
        branch = branch_mask[box]
        for k in range(samples):
            r, c = pad + shift_rows[k], pad + shift_cols[k]
            landed[r:r + height, c:c + width] |= kept_by_bin[k] & branch
        return lattice.mark_window(landed, window, uncertainty)

    _check(stop, m + 1, "its projection")
    stage = StageWorkspace(m + 1, lattice, project(previous.elbow_up), project(previous.elbow_down),
                           _representatives(previous, rows, cols, kept_by_bin, phi, shift_rows, shift_cols, pad, box),
                           certifiable=certifiable).clip(scene)
    stage.set_fiber_component((rows, cols, kept) if start_label else None)
    free_pairs = int(np.count_nonzero(free))
    stage.evidence = {"components": int(count), "component_cells": int(np.count_nonzero(kept.any(axis=1))),
                      "component_pairs": free_pairs if kept is free else int(np.count_nonzero(kept)),
                      "free_pairs": free_pairs, "start_pair_kept": bool(start_label)}
    if within is not None:
        stage.within(within)
    stats = LiftStats(len(pivots), samples, free_pairs, len(pivots) * samples)
    return stage, stats


def _check(stop: TerminationCondition, stage: int, step: str) -> None:
    if stop():
        raise Terminated(f"stopped lifting to R_{stage}R before {step}")


def allowed_children(lattice, rows, cols, samples: int, coarser: StageWorkspace) -> np.ndarray:
    """(P, K) bool: is the pair (pivot cell (rows, cols), bin k) a child of a pair of the
    ``coarser`` lift's fiber component (the pivot cell's parent cell, the bin's parent bin)?

    Why dropping the other pairs is sound: every closed coarse pair around a point of a
    reachable path is in the coarse component (the argument above, one level coarser), and every
    closed fine pair around that point lies in the closed coarse pair of its parent cell and
    parent bin, which holds the point: so the fine pairs around the path are all allowed, and
    the refined component still holds every reachable pair."""
    component = coarser.fiber_component
    parent_rows, parent_cols = lattice.parent_cells(coarser.lattice, rows, cols)
    centres = -math.pi + (np.arange(samples) + 0.5) * TWO_PI / samples
    coarse_bins = component.shape[2]
    parent_bins = np.floor((centres + math.pi) / (TWO_PI / coarse_bins)).astype(int) % coarse_bins
    return component[parent_rows, parent_cols][:, parent_bins]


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
