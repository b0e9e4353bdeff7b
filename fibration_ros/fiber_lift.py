"""Fiber lift: R_mR x S^1 -> R_(m+1)R, checking only link m+1.

Link m+1's collision depends only on its pivot (a position in R_mR) and its absolute orientation,
so earlier links are never re-checked. For soundness the lift over-approximates: a (pivot cell,
orientation interval) pair is dropped only if the link is blocked for every pivot in the cell and
every orientation in the interval, which holds when the link from the cell centre at the interval
centre meets the obstacles eroded by (cell half-diagonal + link length x interval half-width).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base_stage import ARC_MARGIN
from .geometry import TWO_PI, ObstacleGeometry
from .scene import Scene
from .workspace import Representatives, StageWorkspace


@dataclass
class LiftStats:
    pivots: int
    orientations: int
    free_pairs: int
    link_checks: int


def lift(scene: Scene, previous: StageWorkspace, samples: int) -> tuple[StageWorkspace, LiftStats]:
    """Lift R_mR (previous, m = previous.stage) by link m+1 and project to R_(m+1)R."""
    m = previous.stage
    length = scene.arm.link_lengths[m]
    lattice = previous.lattice
    rows, cols = np.nonzero(previous.mask)
    pivots = lattice.centers(rows, cols)
    pivot_radius = lattice.cell / math.sqrt(2.0)
    half_width = math.pi / samples
    uncertainty = pivot_radius + length * half_width
    obstacles = ObstacleGeometry(scene.obstacles, scene.arm.link_radius - uncertainty)
    free = ~obstacles.blocked_orientations(pivots, length, samples, arc_margin=ARC_MARGIN)
    phi = -math.pi + (np.arange(samples) + 0.5) * TWO_PI / samples
    # The tip from a cell centre lands in the cell shifted by round(offset / cell) (exactly: the
    # centre sits half a cell from the cell's corner), so projecting is K shifted ORs of masks.
    shift_rows = np.floor(0.5 + length * np.cos(phi) / lattice.cell).astype(int)
    shift_cols = np.floor(0.5 + length * np.sin(phi) / lattice.cell).astype(int)
    size = lattice.size
    pad = int(math.ceil(length / lattice.cell)) + 1

    def project(branch_mask: np.ndarray) -> np.ndarray:
        free_here = np.zeros((samples, size, size), dtype=bool)
        free_here[:, rows, cols] = (free & branch_mask[rows, cols][:, None]).T
        landed = np.zeros((size + 2 * pad, size + 2 * pad), dtype=bool)
        for k in range(samples):
            r, c = pad + shift_rows[k], pad + shift_cols[k]
            landed[r:r + size, c:c + size] |= free_here[k]
        # A sample may land beyond the lattice (its centre is not a true position); fold the pad
        # onto the border cells, as Lattice.mark clips indices, so no uncertainty disk is lost.
        fold = np.clip(np.arange(size + 2 * pad) - pad, 0, size - 1)
        rows_folded = np.zeros((size, size + 2 * pad), dtype=bool)
        np.logical_or.at(rows_folded, fold, landed)
        folded = np.zeros((size, size), dtype=bool)
        np.logical_or.at(folded.T, fold, rows_folded.T)
        return lattice.mark_cells(folded, uncertainty)

    stage = StageWorkspace(m + 1, lattice, project(previous.elbow_up), project(previous.elbow_down),
                           _representatives(previous, rows, cols, free, phi, shift_rows, shift_cols)
                           ).clip(scene)
    stats = LiftStats(len(pivots), samples, int(free.sum()), len(pivots) * samples)
    return stage, stats


def _representatives(previous: StageWorkspace, rows, cols, free, phi, shift_rows, shift_cols) -> Representatives:
    """Each landing cell keeps the (pivot cell, orientation) of one free sample that lands in it."""
    size = previous.lattice.size
    parent = np.full(size * size, -1, dtype=np.int64)
    orientation = np.zeros(size * size)
    pivot = rows * size + cols
    for k in range(len(phi)):
        ok = free[:, k]
        r, c = rows[ok] + shift_rows[k], cols[ok] + shift_cols[k]
        inside = (r >= 0) & (r < size) & (c >= 0) & (c < size)
        target = r[inside] * size + c[inside]
        parent[target] = pivot[ok][inside]
        orientation[target] = phi[k]
    return Representatives(parent.reshape(size, size), orientation.reshape(size, size), previous, None)
