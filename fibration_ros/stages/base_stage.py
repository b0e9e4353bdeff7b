"""Base stage: the 2R subchain's free configuration space on a grid, its start component,
and the reachable workspaces R_1R and R_2R labelled by det J = l1 l2 sin(q2).

Cells are conservative: a cell is blocked only when every configuration in the closed cell
collides (the link's exact blocked arcs against obstacles eroded by how far the link can move
inside the cell), so the start's component contains every continuous path of links 1-2.

A continuous joint's axis is the circle [-pi, pi) and wraps; a limited joint's axis is its
interval [lower, upper] (never wrapped), tiled by cells of the same width 2 pi / grid. The
tiling overhangs the interval by less than a cell (or falls short of it by under 1e-13 rad,
``_axis``), split evenly: the extra configurations can only add free cells and connections, the
safe side for proofs. (A limit spanning 2 pi or more
is treated as continuous, also the safe side.) So the start's component holds every continuous
path of links 1-2 that respects the limits, and R_1R is the arc the limits of joint 1 allow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fibration_ros.core.geometry import TWO_PI
from fibration_ros.stages.incremental import REACH_MARGIN, BlockedRows, bounding_disk
from fibration_ros.core.scene import Scene, SceneError
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.stages.workspace import Lattice, Representatives, StageWorkspace

# Certificates must not rest on rounding: shrink blocked arcs by this much.
ARC_MARGIN = 1e-9
# a start this close outside a limit (rad) still counts as on it: rounding, not a violation
LIMIT_TOLERANCE = 1e-9
# (rad) a limited axis's cells fall short of its interval by at most this in all (``_axis``)
TILING_SHORTFALL = 5e-14


@dataclass
class BaseOccupancy:
    """Possibly-free cells of the (q1, q2) box and their components (depends on the scene only).

    ``grid`` cells of width 2 pi / grid would cover a full circle; a continuous axis has exactly
    that many, a limited one as many as cover its interval (``shape``).
    """

    grid: int
    free: np.ndarray        # (N1, N2) bool, axis 0 = q1, axis 1 = q2
    components: np.ndarray  # (N1, N2) int, 0 for blocked cells, merged across continuous seams
    link_checks: int
    origins: tuple[float, float] = (-math.pi, -math.pi)   # lower edge of each axis' first cell
    wraps: tuple[bool, bool] = (True, True)               # continuous joint: the axis is a circle
    limits: tuple = (None, None)                          # (lower, upper) of a non-wrapping axis
    joint_names: tuple[str, str] = ("joint1", "joint2")

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    @property
    def half_width(self) -> float:
        return math.pi / self.grid

    @property
    def step(self) -> float:
        return TWO_PI / self.grid

    def centers(self, axis: int = 0) -> np.ndarray:
        """Cell centres of joint ``axis`` (0: q1, 1: q2; the same array when both are continuous)."""
        return self.origins[axis] + (np.arange(self.shape[axis]) + 0.5) * self.step

    def cell_of(self, q1: float, q2: float) -> tuple[int, int]:
        """The cell holding (q1, q2); a limited joint outside its limits is a SceneError."""
        cell = []
        for axis, q in enumerate((q1, q2)):
            if self.wraps[axis]:
                cell.append(int(((q - self.origins[axis]) % TWO_PI) // self.step) % self.grid)
                continue
            lower, upper = self.limits[axis]
            if not lower - LIMIT_TOLERANCE <= q <= upper + LIMIT_TOLERANCE:
                raise SceneError(f"joint '{self.joint_names[axis]}' is at {q}, outside its limits "
                                 f"[{lower}, {upper}]")
            # closed cells: a value on a cell boundary (or the interval's end) may go either side
            cell.append(int(np.clip((q - self.origins[axis]) // self.step, 0, self.shape[axis] - 1)))
        return cell[0], cell[1]


def _axis(limit, grid: int) -> tuple[int, float, bool]:
    """(cells, origin, wraps) of one joint's axis.

    A limit of 2 pi or more is treated as continuous: ignoring a limit only enlarges the
    component and the stage sets (safe for proofs), and keeps the grid at most N x N.
    """
    if limit is None or limit[1] - limit[0] >= TWO_PI:
        return grid, -math.pi, True
    lower, upper = limit
    step = TWO_PI / grid
    cells = max(1, math.ceil((upper - lower) / step - 1e-9))
    # The 1e-9 above keeps a width that is a whole number of cells up to rounding at that
    # number, but it could leave the cells up to 1e-9 of a cell short of the interval (a width
    # of 10 cells x (1 + 1e-10) got 10 cells, 1.2e-11 rad short at each end at grid 256, which a
    # 1e-9 m margin covers only for arms shorter than 80 m). So a cell is added while the
    # tiling is more than TILING_SHORTFALL short: each end is then short by at most half of it
    # plus the rounding of the origin and the cell edges (under 2e-14 rad for limits within
    # MAX_JOINT_ANGLE), under 1e-13 rad in all: a configuration inside the limits that no cell
    # holds lies within 1e-13 rad of one that a cell does, and moves no arm point more than
    # 1e-13 L (L the arm's length), inside the 1e-9 m margins for arms up to 10 km.
    while cells * step < (upper - lower) - TILING_SHORTFALL:
        cells += 1
    return cells, lower - 0.5 * (cells * step - (upper - lower)), False


def link1_blocked(scene: Scene, grid: int, caches: dict | None = None,
                  stop: TerminationCondition = never) -> np.ndarray:
    """(cells of the q1 axis,) bool: link 1 collides everywhere in the closed q1 cell.

    Link 1 inside a cell: fixed pivot, orientation within h of the centre -> moves <= l1 h.
    Orientation samples phi_k = origin1 + h + k 2h (mod 2 pi) are the q1 centres (k = i mod N).
    """
    arm = scene.arm
    h = math.pi / grid
    rows, origin1, _ = _axis(arm.joint_limits[0], grid)
    length, grow = arm.link_lengths[0], arm.link_radius - arm.link_lengths[0] * h
    link1 = _blocked_rows(caches, ("base_link1", grid), np.zeros((1, 2)), length, grid, grow,
                          phase=origin1 + h, arc_margin=ARC_MARGIN)
    # only obstacles within the link's reach can block it (the row is the same without the
    # others, and compiling far polygons' offsets is most of the cost)
    near = tuple(o for o in scene.obstacles if _within(o, length + max(grow, 0.0)))
    return link1.rows(near, np.zeros(1, dtype=np.int64), stop)[0][np.arange(rows) % grid]


def _within(obstacle, reach: float) -> bool:
    """Can the obstacle come within ``reach`` of the base (by its bounding disk)?"""
    centre, radius = bounding_disk(obstacle)
    return float(np.linalg.norm(centre)) - radius <= reach + REACH_MARGIN


def link1_arc(scene: Scene, grid: int, q1: float, caches: dict | None = None) -> np.ndarray | None:
    """Centres of the q1 cells of the start's arc of link 1 alone: the cells connected to the
    start's cell through cells where link 1 is not certainly blocked (wrapping on a continuous
    joint). Links 2.. only remove configurations, so the start's base component lies over these
    cells: their elbow disks contain R_1R, at the cost of one link's row. None when the start's
    own cell counts as blocked (rounding: claim nothing)."""
    limit = scene.arm.joint_limits[0]
    rows, origin1, wrap1 = _axis(limit, grid)
    free = ~link1_blocked(scene, grid, caches)
    step = TWO_PI / grid
    if wrap1:
        start = int(((q1 - origin1) % TWO_PI) // step) % grid
    else:
        start = int(np.clip((q1 - origin1) // step, 0, rows - 1))
    if not free[start]:
        return None
    labels, _ = ndimage.label(free)
    arc = labels == labels[start]
    if wrap1 and free[0] and free[-1] and (arc[0] or arc[-1]):
        arc |= (labels == labels[0]) | (labels == labels[-1])   # the run across the q1 = +-pi seam
    return origin1 + (np.nonzero(arc)[0] + 0.5) * step


def build_occupancy(scene: Scene, grid: int, caches: dict | None = None,
                    stop: TerminationCondition = never) -> BaseOccupancy:
    """``caches``: BlockedRows kept across obstacle changes (incremental), filled on first use.
    ``stop``: the termination condition, asked between chunks of the links' rows (Terminated)."""
    arm = scene.arm
    l1, l2 = arm.link_lengths[:2]
    radius = arm.link_radius
    h = math.pi / grid
    (rows, origin1, wrap1), (cols, origin2, wrap2) = (_axis(limit, grid) for limit in arm.joint_limits[:2])
    centers1 = origin1 + (np.arange(rows) + 0.5) * 2 * h
    blocked1 = link1_blocked(scene, grid, caches, stop)
    # Link 2: pivot within l1 h of its centre position, orientation q1 + q2 within 2h.
    pivots = l1 * np.stack([np.cos(centers1), np.sin(centers1)], axis=1)
    # q1_i + q2_j = origin1 + origin2 + (i + j + 1) 2h: sample phi_k = origin1 + origin2 + k 2h,
    # read k = i + j + 1 (mod N: the orientation of link 2 is an angle even when q1, q2 are not).
    link2 = _blocked_rows(caches, ("base_link2", grid), pivots, l2, grid, radius - (l1 * h + 2 * l2 * h),
                          phase=origin1 + origin2, arc_margin=ARC_MARGIN)
    by_orientation = link2.rows(scene.obstacles, np.arange(rows), stop)
    orientation = (np.arange(rows)[:, None] + np.arange(cols)[None, :] + 1) % grid
    blocked2 = np.take_along_axis(by_orientation, orientation, axis=1)
    free = ~(blocked1[:, None] | blocked2)
    return BaseOccupancy(grid, free, toroidal_components(free, (wrap1, wrap2)),
                         link_checks=grid + rows * grid, origins=(origin1, origin2), wraps=(wrap1, wrap2),
                         limits=tuple(None if wrap else limit for wrap, limit in
                                      zip((wrap1, wrap2), arm.joint_limits[:2])),
                         joint_names=arm.joint_names[:2])


def _blocked_rows(caches: dict | None, key, pivots, length, samples, grow, **options) -> BlockedRows:
    """The cache's BlockedRows for ``key`` (a fresh one, not kept, without a cache)."""
    if caches is None:
        return BlockedRows(pivots, length, samples, grow, **options)
    if key not in caches:
        caches[key] = BlockedRows(pivots, length, samples, grow, **options)
    return caches[key]


def toroidal_components(free: np.ndarray, wraps: tuple[bool, bool] = (True, True)) -> np.ndarray:
    """Face-connected components of a boolean grid (labels >= 1, 0 = blocked), wrapping around
    the axes flagged in ``wraps`` (continuous joints) and never around a limited joint's axis.

    ndimage.label finds the planar components; labels that touch across the q = +-pi seams are
    then merged as a graph problem.
    """
    labels, count = ndimage.label(free)
    if count == 0:
        return labels
    seams = [np.zeros((0, 2), dtype=labels.dtype)]
    if wraps[0]:
        seams.append(np.stack([labels[0, :], labels[-1, :]], axis=1))
    if wraps[1]:
        seams.append(np.stack([labels[:, 0], labels[:, -1]], axis=1))
    pairs = np.concatenate(seams)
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


@dataclass
class ComponentSamples:
    """The start's base component as disks: R_1R lies in the disks (elbows, l1 h) of its q1
    cells, R_2R in the disks (tips, h (l1 + 2 l2)) of its cells (build_base_stage marks them)."""

    cells: np.ndarray        # (M, 2) grid indices of the component
    q1_cells: np.ndarray     # (M1,) its q1 cells
    elbows: np.ndarray       # (M1, 2) elbow at each q1 cell's centre
    tips: np.ndarray         # (M, 2) tip of link 2 at each cell's centre
    elbow_uncertainty: float
    tip_uncertainty: float


def component_samples(scene: Scene, occupancy: BaseOccupancy, start_cell: tuple[int, int]) -> ComponentSamples | None:
    """None when the start's cell is blocked (then every configuration in it collides)."""
    component = int(occupancy.components[start_cell])
    if component == 0:
        return None
    l1, l2 = scene.arm.link_lengths[:2]
    h = occupancy.half_width
    member = occupancy.components == component
    cells = np.argwhere(member)
    centers1, centers2 = occupancy.centers(0), occupancy.centers(1)
    q1, q2 = centers1[cells[:, 0]], centers2[cells[:, 1]]
    tips = l1 * np.stack([np.cos(q1), np.sin(q1)], axis=1) + l2 * np.stack([np.cos(q1 + q2), np.sin(q1 + q2)], axis=1)
    # each closed cell's arc of elbows is within l1 h of its centre's elbow; the tip moves by
    # <= h (l1 + l2) with q1 and <= h l2 with q2
    q1_cells = np.nonzero(member.any(axis=1))[0]
    elbows = l1 * np.stack([np.cos(centers1[q1_cells]), np.sin(centers1[q1_cells])], axis=1)
    return ComponentSamples(cells, q1_cells, elbows, tips, l1 * h, h * (l1 + 2 * l2))


def build_base_stage(scene: Scene, occupancy: BaseOccupancy, start_cell: tuple[int, int],
                     lattice: Lattice) -> BaseStage | None:
    """None when the start's cell is blocked (then every configuration in it collides)."""
    samples = component_samples(scene, occupancy, start_cell)
    if samples is None:
        return None
    component = int(occupancy.components[start_cell])
    h = occupancy.half_width
    cells, tip = samples.cells, samples.tips
    centers1, centers2 = occupancy.centers(0), occupancy.centers(1)
    q2 = centers2[cells[:, 1]]

    # R_1R: the elbow over the component's q1 cells, which lie in the limit box: with joint 1
    # limited this is the arc the limits allow.
    r1_mask = lattice.mark(samples.elbows, samples.elbow_uncertainty)
    r1 = StageWorkspace(1, lattice, r1_mask, r1_mask.copy()).clip(scene)

    # det J = l1 l2 sin(q2) can be >= 0 in the closed cell [low, high] iff it meets [0, pi] + 2 pi k,
    # <= 0 iff it meets [pi, 2 pi] + 2 pi k (a limited q2 need not lie in [-pi, pi)); the 1e-12
    # counts a touching end as meeting, the side that keeps both labels.
    low, width = q2 - h, 2 * h
    phase = np.mod(low, TWO_PI)
    up = (phase <= math.pi + 1e-12) | (phase + width >= TWO_PI - 1e-12)
    down = (phase >= math.pi - 1e-12) | (phase + width >= math.pi - 1e-12) | (phase <= 1e-12)
    uncertainty = samples.tip_uncertainty
    parent = np.full(lattice.size * lattice.size, -1, dtype=np.int64)
    landing = np.clip(lattice.index(tip), 0, lattice.size - 1)
    parent[landing[:, 0] * lattice.size + landing[:, 1]] = cells[:, 0] * occupancy.shape[1] + cells[:, 1]
    representatives = Representatives(parent.reshape(lattice.size, lattice.size), None, None,
                                      (centers1, centers2))
    r2 = StageWorkspace(2, lattice, lattice.mark(tip[up], uncertainty),
                        lattice.mark(tip[down], uncertainty), representatives).clip(scene)
    return BaseStage(occupancy, component, cells, r1, r2)
