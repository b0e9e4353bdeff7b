"""Base stage: the 2R subchain's free configuration space on a toroidal grid, its start component,
and the reachable workspaces R_1R and R_2R labelled by det J = l1 l2 sin(q2).

Cells are conservative: a cell of T^2 is blocked only when every configuration in the closed cell
collides (the link's exact blocked arcs against obstacles eroded by how far the link can move
inside the cell), so the start's component contains every continuous path of links 1-2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .geometry import TWO_PI, ObstacleGeometry
from .scene import Scene
from .workspace import Lattice, Representatives, StageWorkspace

# Certificates must not rest on rounding: shrink blocked arcs by this much.
ARC_MARGIN = 1e-9


@dataclass
class BaseOccupancy:
    """Possibly-free cells of T^2 and their wrap-around components (depends on the scene only)."""

    grid: int
    free: np.ndarray        # (N, N) bool, axis 0 = q1, axis 1 = q2
    components: np.ndarray  # (N, N) int, 0 for blocked cells, merged across the seams
    link_checks: int

    @property
    def half_width(self) -> float:
        return math.pi / self.grid

    def centers(self) -> np.ndarray:
        return -math.pi + (np.arange(self.grid) + 0.5) * TWO_PI / self.grid

    def cell_of(self, q1: float, q2: float) -> tuple[int, int]:
        step = TWO_PI / self.grid
        return (int(((q1 + math.pi) % TWO_PI) // step) % self.grid,
                int(((q2 + math.pi) % TWO_PI) // step) % self.grid)


def build_occupancy(scene: Scene, grid: int) -> BaseOccupancy:
    l1, l2 = scene.arm.link_lengths[:2]
    radius = scene.arm.link_radius
    h = math.pi / grid
    centers = -math.pi + (np.arange(grid) + 0.5) * 2 * h
    # Link 1 inside a cell: fixed pivot, orientation within h of the centre -> moves <= l1 h.
    link1 = ObstacleGeometry(scene.obstacles, radius - l1 * h)
    blocked1 = link1.blocked_orientations(np.zeros((1, 2)), l1, grid, arc_margin=ARC_MARGIN)[0]
    # Link 2: pivot within l1 h of its centre position, orientation q1 + q2 within 2h.
    link2 = ObstacleGeometry(scene.obstacles, radius - (l1 * h + 2 * l2 * h))
    pivots = l1 * np.stack([np.cos(centers), np.sin(centers)], axis=1)
    # q1_i + q2_j = (i + j + 1) 2h - 2 pi: sample phi_k = k 2h and read k = i + j + 1 (mod N).
    by_orientation = link2.blocked_orientations(pivots, l2, grid, phase=0.0, arc_margin=ARC_MARGIN)
    i, j = np.meshgrid(np.arange(grid), np.arange(grid), indexing="ij")
    blocked2 = by_orientation[i, (i + j + 1) % grid]
    free = ~(blocked1[:, None] | blocked2)
    return BaseOccupancy(grid, free, toroidal_components(free), link_checks=grid + grid * grid)


def toroidal_components(free: np.ndarray) -> np.ndarray:
    """Face-connected components of a boolean grid on the torus (labels >= 1, 0 = blocked).

    ndimage.label finds the planar components; labels that touch across the q = +-pi seams are
    then merged as a graph problem.
    """
    labels, count = ndimage.label(free)
    if count == 0:
        return labels
    pairs = np.concatenate([np.stack([labels[0, :], labels[-1, :]], axis=1),
                            np.stack([labels[:, 0], labels[:, -1]], axis=1)])
    pairs = pairs[(pairs[:, 0] > 0) & (pairs[:, 1] > 0)]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count + 1, count + 1))
    _, merged = connected_components(graph, directed=False)
    root = merged + 1
    root[0] = 0
    return root[labels]


@dataclass
class BaseStage:
    """The start's component of T^2 and the workspaces it reaches."""

    occupancy: BaseOccupancy
    component: int
    cells: np.ndarray      # (M, 2) grid indices of the component
    r1: StageWorkspace
    r2: StageWorkspace

    @property
    def cell_count(self) -> int:
        return len(self.cells)


def build_base_stage(scene: Scene, occupancy: BaseOccupancy, start_cell: tuple[int, int],
                     lattice: Lattice) -> BaseStage | None:
    """None when the start's cell is blocked (then every configuration in it collides)."""
    component = int(occupancy.components[start_cell])
    if component == 0:
        return None
    l1, l2 = scene.arm.link_lengths[:2]
    h = occupancy.half_width
    cells = np.argwhere(occupancy.components == component)
    centers = occupancy.centers()
    q1, q2 = centers[cells[:, 0]], centers[cells[:, 1]]
    elbow = np.stack([np.cos(q1), np.sin(q1)], axis=1) * l1
    tip = elbow + l2 * np.stack([np.cos(q1 + q2), np.sin(q1 + q2)], axis=1)

    q1_cells = np.unique(cells[:, 0])
    elbow_positions = l1 * np.stack([np.cos(centers[q1_cells]), np.sin(centers[q1_cells])], axis=1)
    r1_mask = lattice.mark(elbow_positions, l1 * h)
    r1 = StageWorkspace(1, lattice, r1_mask, r1_mask.copy()).clip(scene)

    # det J = l1 l2 sin(q2) can be >= 0 in the closed cell iff it meets [0, pi] (q2 = -pi is pi).
    low, high = q2 - h, q2 + h
    up = (high >= 0) | (low <= -math.pi + 1e-12)
    down = (low <= 0) | (high >= math.pi - 1e-12)
    uncertainty = h * (l1 + 2 * l2)  # q1 moves the tip by <= h (l1 + l2), q2 by <= h l2
    parent = np.full(lattice.size * lattice.size, -1, dtype=np.int64)
    landing = np.clip(lattice.index(tip), 0, lattice.size - 1)
    parent[landing[:, 0] * lattice.size + landing[:, 1]] = cells[:, 0] * occupancy.grid + cells[:, 1]
    representatives = Representatives(parent.reshape(lattice.size, lattice.size), None, None, centers)
    r2 = StageWorkspace(2, lattice, lattice.mark(tip[up], uncertainty),
                        lattice.mark(tip[down], uncertainty), representatives).clip(scene)
    return BaseStage(occupancy, component, cells, r1, r2)
