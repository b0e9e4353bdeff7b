"""Which cells of an occupancy grid an arm's motion meets: where a motion through unseen space
goes, for the user to look at.

Along the straight joint motion between two configurations a point of link k moves at most D_k
(``link_displacement_bounds``), so it stays within D_k / 2 of where it was at one end or the
other: the links of both ends, thickened by the link radius plus D_k / 2, hold everything the
link sweeps. Motions are split until D_k / 2 is below SWEEP_STEP, and the cells meeting the
union of those capsules are the ones reported: every cell the motion meets, and perhaps a few it
passes within SWEEP_STEP of (an outer approximation). Motions a caller has certified clear of
the cells (``steps``) are left out: they meet none.
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from fibration_ros.core.grid_obstacles import cell_rectangles
from fibration_ros.core.kinematics import joint_positions, link_displacement_bounds
from fibration_ros.core.occupancy_grid import OccupancyGrid
from fibration_ros.core.scene import Arm

# (m) the most a link's capsule is thickened beyond its radius
SWEEP_STEP = 0.01
# configurations the sweep is split into, at most (a longer motion gets thicker capsules)
MAX_SWEEP_CONFIGURATIONS = 20000


def _split(arm: Arm, positions: np.ndarray, steps: np.ndarray, thickening: float) -> tuple[np.ndarray, np.ndarray]:
    """The motions ``steps`` (indices t of positions[t] -> positions[t + 1]) split so that no
    link's D_k / 2 exceeds ``thickening`` (or into at most MAX_SWEEP_CONFIGURATIONS in all);
    returns the configurations (both ends of every motion) and, per configuration and link, the
    half displacement of its piece of motion."""
    moves = positions[steps + 1] - positions[steps]
    bounds = link_displacement_bounds(arm.link_lengths, moves).max(axis=1)
    pieces = np.maximum(1, np.ceil(bounds / (2 * thickening))).astype(np.int64)
    if pieces.sum() > MAX_SWEEP_CONFIGURATIONS:
        pieces = np.maximum(1, np.floor(pieces * (MAX_SWEEP_CONFIGURATIONS / pieces.sum()))).astype(np.int64)
    motion = np.repeat(np.arange(len(steps)), pieces + 1)
    fraction = np.concatenate([np.arange(p + 1) / p for p in pieces])
    configurations = positions[steps[motion]] + fraction[:, None] * moves[motion]
    half = link_displacement_bounds(arm.link_lengths, moves / pieces[:, None]) / 2
    return configurations, half[motion]


def _capsules(grid: OccupancyGrid, arm: Arm, positions: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Polygons (cell units) that hold everything the links sweep along the motions ``steps``."""
    if len(steps):
        configurations, reach = _split(arm, positions, steps, SWEEP_STEP)
    else:
        configurations, reach = positions, np.zeros(positions.shape)
    joints = grid.to_grid(joint_positions(arm.link_lengths, configurations))
    starts, ends = joints[:, :-1].reshape(-1, 2), joints[:, 1:].reshape(-1, 2)
    radii = ((arm.link_radius + reach) / grid.resolution).reshape(-1) * (1 + 1e-9) + 1e-9
    # shapely's round caps are inscribed 16-gons: this radius makes them circumscribe the caps
    return shapely.buffer(shapely.linestrings(np.stack([starts, ends], axis=1)),
                          radii / math.cos(math.pi / 16), quad_segs=4)


def swept_cells(grid: OccupancyGrid, cells: np.ndarray, arm: Arm, positions, steps=None) -> tuple[np.ndarray, bool]:
    """The True cells of the (height, width) mask ``cells`` that the arm moving along the
    straight joint motions through ``positions`` may meet (every one it meets is among them),
    and whether it may leave the grid. ``steps``: a (T - 1,) mask of the motions to sweep (the
    others certified clear of the cells); default every one."""
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    steps = np.ones(len(positions) - 1, dtype=bool) if steps is None else np.asarray(steps, dtype=bool)
    met = np.zeros(cells.shape, dtype=bool)
    if len(positions) > 1 and not steps.any():
        return met, False
    capsules = _capsules(grid, arm, positions, np.nonzero(steps)[0])
    leaves = bool((~shapely.within(capsules, shapely.box(0.0, 0.0, float(grid.width), float(grid.height)))).any())
    low, high = np.split(shapely.total_bounds(capsules), 2)
    c0, r0 = np.clip(np.floor(low).astype(int), 0, None)
    c1, r1 = np.ceil(high).astype(int)
    rows, columns = np.nonzero(cells[r0:r1, c0:c1])
    rows, columns = rows + r0, columns + c0
    if len(rows):
        swept = shapely.union_all(capsules)
        shapely.prepare(swept)
        hits = shapely.intersects(swept, shapely.box(columns, rows, columns + 1.0, rows + 1.0))
        met[rows[hits], columns[hits]] = True
    return met, leaves


def cells_report(grid: OccupancyGrid, mask: np.ndarray) -> dict:
    """A set of cells for an answer: how many, as rectangles of cells [column0, row0, column1,
    row1) (half-open, whole cells), and their bounds in the plane (m)."""
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not len(rows):
        return {"cells": 0, "rectangles": [], "bounds": None}
    r0, c0 = rows[0], columns[0]   # the cells' window: the rest of a large map holds none
    rectangles = cell_rectangles(mask[r0:rows[-1] + 1, c0:columns[-1] + 1]) + np.array([c0, r0, c0, r0])
    corners = np.concatenate([rectangles[:, [0, 1]], rectangles[:, [2, 1]], rectangles[:, [2, 3]],
                              rectangles[:, [0, 3]]]).astype(float)
    plane = grid.to_plane(corners)
    bounds = [*plane.min(axis=0).tolist(), *plane.max(axis=0).tolist()]
    return {"cells": int(mask.sum()), "rectangles": rectangles.tolist(), "bounds": bounds}
