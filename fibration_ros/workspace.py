"""Reachable workspaces R_mR on a square lattice, kept per det J branch.

A lattice cell is marked when some truly reachable position may lie in it: every stage marks the
cells met by disks (sample point, uncertainty radius), so a marked set always contains the true
reachable set. That over-approximation is what makes the certificates sound.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from functools import lru_cache

import numpy as np
from scipy import ndimage

from .geometry import ObstacleGeometry
from .scene import Scene


@dataclass(frozen=True)
class Lattice:
    cell: float
    half_extent: float   # covers [-half_extent, half_extent]^2

    @property
    def size(self) -> int:
        return int(math.ceil(2 * self.half_extent / self.cell))

    def index(self, points: np.ndarray) -> np.ndarray:
        return np.floor((points + self.half_extent) / self.cell).astype(np.int64)

    def centers(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return np.stack([(rows + 0.5) * self.cell - self.half_extent,
                         (cols + 0.5) * self.cell - self.half_extent], axis=-1)

    def annulus(self, inner: float, outer: float) -> np.ndarray:
        """Cells that meet the closed annulus inner <= |x| <= outer (with a rounding margin)."""
        axis = (np.arange(self.size) + 0.5) * self.cell - self.half_extent
        distance = np.hypot(axis[:, None], axis[None, :])
        half_diagonal = self.cell / math.sqrt(2.0) + 1e-9
        return (distance - half_diagonal <= outer) & (distance + half_diagonal >= inner)

    def mark(self, points: np.ndarray, uncertainty: float) -> np.ndarray:
        """Mask of cells that meet some disk(point, uncertainty)."""
        mask = np.zeros((self.size, self.size), dtype=bool)
        if len(points):
            index = np.clip(self.index(points), 0, self.size - 1)
            mask[index[:, 0], index[:, 1]] = True
        return self.mark_cells(mask, uncertainty)

    def mark_cells(self, containing: np.ndarray, uncertainty: float) -> np.ndarray:
        """Cells meeting disk(x, e) for some x in a ``containing`` cell.

        Such a cell's centre is within e + cell/sqrt2 of x, and x within cell/sqrt2 of its own
        cell's centre: dilate by e + sqrt2 cell (in centre distance).
        """
        radius = uncertainty / self.cell + math.sqrt(2.0)
        reach = int(math.floor(radius))
        offsets = np.arange(-reach, reach + 1)
        footprint = offsets[:, None] ** 2 + offsets[None, :] ** 2 <= radius ** 2
        return ndimage.binary_dilation(containing, structure=footprint)


@lru_cache(maxsize=8)
def _outside_obstacles(lattice: Lattice, scene: Scene) -> np.ndarray:
    """Cells not wholly inside an obstacle grown by the link radius: a cell is dropped only when
    its centre lies in the grown obstacle eroded by the half-diagonal (and a rounding margin)."""
    inside = ObstacleGeometry(scene.obstacles, scene.arm.link_radius - lattice.cell / math.sqrt(2.0) - 1e-9)
    axis = (np.arange(lattice.size) + 0.5) * lattice.cell - lattice.half_extent
    xs, ys = np.meshgrid(axis, axis, indexing="ij")
    centers = np.stack([xs.ravel(), ys.ravel()], axis=1)
    return ~inside.points_inside(centers).reshape(lattice.size, lattice.size)


@dataclass
class Representatives:
    """One representative configuration per lattice cell, stored as a chain of parents.

    Stage 2 cells point at the base grid cell (q1, q2) whose centre they came from; stage m > 2
    cells point at a cell of stage m-1 and keep link m's absolute orientation, so a whole
    configuration is read back by walking the chain (cheap, and memory stays one int and one
    float per cell and stage).
    """

    parent: np.ndarray                 # (size, size) int64 flat index, -1 where no sample landed
    orientation: np.ndarray | None     # (size, size) absolute orientation of link m (m > 2)
    previous: "StageWorkspace | None"  # stage m-1 (m > 2)
    base_centers: tuple | None         # the base grid's (q1, q2) cell centres (m = 2)


@dataclass
class StageWorkspace:
    """R_mR: possible positions of the tip of link m, split by the 2R base's det J sign."""

    stage: int
    lattice: Lattice
    elbow_up: np.ndarray     # bool mask: reachable with det J >= 0 (q2 in [0, pi])
    elbow_down: np.ndarray   # bool mask: reachable with det J <= 0
    representatives: Representatives | None = None

    def clip(self, scene: Scene) -> "StageWorkspace":
        """Drop cells no tip of link m can be in: outside the chain's reach annulus
        max(0, 2 max l - sum l) <= |x| <= sum l (over links 1..m), or wholly inside an obstacle
        (grown by the link radius: the tip is a point of the arm)."""
        lengths = scene.arm.link_lengths[:self.stage]
        allowed = self.lattice.annulus(max(0.0, 2 * max(lengths) - sum(lengths)), sum(lengths))
        allowed &= _outside_obstacles(self.lattice, scene)
        self.elbow_up &= allowed
        self.elbow_down &= allowed
        return self

    def representative_configurations(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(k, m) joint angles of the cells' representatives; rows of NaN where a cell has none.

        They are samples (cell centres of the stage before), not verified configurations: the
        planner uses them as seeds.
        """
        count = len(rows)
        absolute = np.full((count, self.stage), np.nan)
        index = rows * self.lattice.size + cols
        have = np.ones(count, dtype=bool)
        stage = self
        while stage.stage > 2:
            reps = stage.representatives
            found = reps.parent.ravel()[index]
            have &= found >= 0
            absolute[:, stage.stage - 1] = reps.orientation.ravel()[index]
            index = np.where(found >= 0, found, 0)
            stage = reps.previous
        parent = stage.representatives.parent.ravel()[index]
        have &= parent >= 0
        centers1, centers2 = stage.representatives.base_centers
        q1 = centers1[np.where(have, parent, 0) // len(centers2)]
        q2 = centers2[np.where(have, parent, 0) % len(centers2)]
        absolute[:, 0], absolute[:, 1] = q1, q1 + q2
        q = np.diff(absolute, axis=1, prepend=0.0)
        q[~have] = np.nan
        return q

    @property
    def cell_size(self) -> float:
        return self.lattice.cell

    @property
    def mask(self) -> np.ndarray:
        return self.elbow_up | self.elbow_down

    @property
    def cell_count(self) -> int:
        return int(self.mask.sum())

    @property
    def centers(self) -> np.ndarray:
        rows, cols = np.nonzero(self.mask)
        return self.lattice.centers(rows, cols)

    @property
    def branch(self) -> np.ndarray:
        """Per centre: +1 only elbow-up, -1 only elbow-down, 0 both."""
        rows, cols = np.nonzero(self.mask)
        up, down = self.elbow_up[rows, cols], self.elbow_down[rows, cols]
        return np.where(up & down, 0, np.where(up, 1, -1)).astype(np.int8)

    def distance_to(self, point) -> float:
        """Lower bound on the distance from ``point`` to any position in the set (inf if empty)."""
        centers = self.centers
        if not len(centers):
            return math.inf
        nearest = np.linalg.norm(centers - np.asarray(point, dtype=float), axis=1).min()
        return max(0.0, float(nearest) - self.lattice.cell / math.sqrt(2.0))
