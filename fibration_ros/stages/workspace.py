"""Reachable workspaces R_mR on a square lattice, kept per det J branch.

A lattice cell is marked when some truly reachable position may lie in it: every stage marks the
cells met by disks (sample point, uncertainty radius), so a marked set always contains the true
reachable set. That over-approximation is what makes the certificates sound.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy import ndimage

from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.core.scene import Circle, Scene


# the widest lattice a stage or heuristic builds: a lift's product array is side^2 x bins, and an
# arm hundreds of metres long at the default 4 cm cell would need 1e8+ cells (a MemoryError);
# 1024 keeps every resolution the limits allow for arms up to about 2.5 m, and 0.04 m to 20 m
MAX_LATTICE_SIDE = 1024


def covering_cell(reach: float, cell: float, max_side: int = MAX_LATTICE_SIDE) -> float:
    """``cell`` doubled until a lattice covering the disk of radius ``reach`` (plus two cells)
    has at most ``max_side`` cells a side. Any cell size keeps the stage sets sound (each
    marked cell is conservative); coarser cells only weaken their proofs. Powers of two, so a
    chain one level finer still nests in its coarser one."""
    while 2 * (reach + 2 * cell) / cell > max_side:
        cell *= 2
    return cell


@dataclass(frozen=True)
class Lattice:
    """A square lattice of cells of side ``cell`` covering [-half_extent, half_extent]^2."""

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
        """Cells that meet the closed annulus inner <= |x| <= outer (with a rounding margin);
        read-only (cached: every stage of a chain clips with one)."""
        return _annulus(self, inner, outer)

    def _annulus(self, inner: float, outer: float) -> np.ndarray:
        axis = (np.arange(self.size) + 0.5) * self.cell - self.half_extent
        distance = np.hypot(axis[:, None], axis[None, :])
        half_diagonal = self.cell / math.sqrt(2.0) + 1e-9
        mask = (distance - half_diagonal <= outer) & (distance + half_diagonal >= inner)
        mask.flags.writeable = False
        return mask

    def mark(self, points: np.ndarray, uncertainty: float) -> np.ndarray:
        """Mask of cells that meet some disk(point, uncertainty)."""
        mask = np.zeros((self.size, self.size), dtype=bool)
        if len(points):
            index = np.clip(self.index(points), 0, self.size - 1)
            mask[index[:, 0], index[:, 1]] = True
        return self.mark_cells(mask, uncertainty)

    def mark_window(self, landed: np.ndarray, window: tuple[int, int], uncertainty: float) -> np.ndarray:
        """``mark_cells`` of a mask given on a window whose first cell is lattice cell ``window``
        (it may overhang the lattice): cells beyond the lattice fold onto its border cells, as
        ``mark`` clips indices, so no uncertainty disk is lost; the dilation runs on the window
        grown by its reach only."""
        size = self.size
        top, left = window
        landed = landed.copy()
        first_row, end_row = max(0, -top), min(landed.shape[0], size - top)
        first_col, end_col = max(0, -left), min(landed.shape[1], size - left)
        if first_row > 0:
            landed[first_row] |= landed[:first_row].any(axis=0)
        if end_row < landed.shape[0]:
            landed[end_row - 1] |= landed[end_row:].any(axis=0)
        if first_col > 0:
            landed[:, first_col] |= landed[:, :first_col].any(axis=1)
        if end_col < landed.shape[1]:
            landed[:, end_col - 1] |= landed[:, end_col:].any(axis=1)
        inside = landed[first_row:end_row, first_col:end_col]
        row, col = top + first_row, left + first_col   # lattice cell of inside[0, 0]
        reach = int(math.floor(uncertainty / self.cell + math.sqrt(2.0)))
        low_row, low_col = max(0, row - reach), max(0, col - reach)
        high_row = min(size, row + inside.shape[0] + reach)
        high_col = min(size, col + inside.shape[1] + reach)
        grown = np.zeros((high_row - low_row, high_col - low_col), dtype=bool)
        grown[row - low_row:row - low_row + inside.shape[0], col - low_col:col - low_col + inside.shape[1]] = inside
        mask = np.zeros((size, size), dtype=bool)
        mask[low_row:high_row, low_col:high_col] = self.mark_cells(grown, uncertainty)
        return mask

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


@lru_cache(maxsize=64)
def _annulus(lattice: Lattice, inner: float, outer: float) -> np.ndarray:
    return lattice._annulus(inner, outer)


@lru_cache(maxsize=8)
def _outside_obstacles(lattice: Lattice, scene: Scene) -> np.ndarray:
    """Cells not wholly inside an obstacle grown by the link radius: a cell is dropped only when
    its centre lies in the grown obstacle eroded by the half-diagonal (and a rounding margin).

    Only the centres inside some obstacle's bounding box (grown likewise) can be inside, so only
    they are tested (a cell left untested is kept: the side that keeps every set a superset).
    """
    grow = scene.arm.link_radius - lattice.cell / math.sqrt(2.0) - 1e-9
    outside = np.ones((lattice.size, lattice.size), dtype=bool)
    candidates = np.zeros_like(outside)
    # only the obstacles whose box meets the lattice are compiled: the others can hold no
    # centre, and compiling them (an erosion of each polygon) cost seconds for far clutter
    meeting = []
    for obstacle in scene.obstacles:
        low, high = _bounding_box(obstacle)
        first = np.clip(lattice.index(np.asarray(low) - max(grow, 0.0)), 0, lattice.size)
        last = np.clip(lattice.index(np.asarray(high) + max(grow, 0.0)) + 1, 0, lattice.size)
        if (first < last).all():
            candidates[first[0]:last[0], first[1]:last[1]] = True
            meeting.append(obstacle)
    rows, cols = np.nonzero(candidates)
    if len(rows):
        inside = ObstacleGeometry(tuple(meeting), grow)
        outside[rows, cols] = ~inside.points_inside(lattice.centers(rows, cols))
    return outside


def _bounding_box(obstacle) -> tuple[tuple[float, float], tuple[float, float]]:
    """(lower corner, upper corner) of an obstacle's axis-aligned bounding box."""
    if isinstance(obstacle, Circle):
        (x, y), r = obstacle.center, obstacle.radius
        return (x - r, y - r), (x + r, y + r)
    shell = np.asarray(obstacle.shell, dtype=float)   # holes lie inside the shell
    (x0, y0), (x1, y1) = shell.min(axis=0), shell.max(axis=0)
    return (float(x0), float(y0)), (float(x1), float(y1))


def finer_lattice(lattice: Lattice, level: int) -> Lattice:
    """The lattice whose cells split each of ``lattice``'s into 2^level x 2^level: the same half
    extent, so the cells nest exactly (its index arrays are taken 2^level times as long, the
    last coarse row and column's overhang beyond the half extent included)."""
    return Lattice(lattice.cell / (1 << level), lattice.half_extent)


@dataclass
class FineCover:
    """A stage set known more finely than its lattice: ``mask`` over the cells of the lattice
    2^level times finer (``finer_lattice``; shape (2^level size, 2^level size)), holding every
    truly reachable position as the coarse mask does. The coarse mask is its cells' parents."""

    lattice: Lattice   # the coarse lattice
    level: int
    mask: np.ndarray

    @property
    def fine(self) -> Lattice:
        return finer_lattice(self.lattice, self.level)

    def at_level(self, level: int) -> np.ndarray:
        """The cells of the lattice 2^level times finer (level <= self.level) holding a marked
        fine cell."""
        factor = 1 << (self.level - level)
        side = self.mask.shape[0] // factor
        return self.mask.reshape(side, factor, side, factor).any(axis=(1, 3))

    def distance_to(self, point) -> float:
        """Lower bound on the distance from ``point`` to the marked fine cells (inf if none)."""
        rows, cols = np.nonzero(self.mask)
        if not len(rows):
            return math.inf
        fine = self.fine
        nearest = np.linalg.norm(fine.centers(rows, cols) - np.asarray(point, dtype=float), axis=1).min()
        return max(0.0, float(nearest) - fine.cell / math.sqrt(2.0))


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


class LazyRepresentatives:
    """``Representatives`` built on first use: a lift's are read only when a chain is walked back
    to configurations (the search's guide), and most chains never are. ``build`` returns them."""

    def __init__(self, build):
        self._build, self._built = build, None

    def _get(self) -> Representatives:
        if self._built is None:
            self._built, self._build = self._build(), None
        return self._built

    @property
    def parent(self) -> np.ndarray:
        return self._get().parent

    @property
    def orientation(self) -> np.ndarray | None:
        return self._get().orientation

    @property
    def previous(self) -> "StageWorkspace | None":
        return self._get().previous

    @property
    def base_centers(self) -> tuple | None:
        return self._get().base_centers


@dataclass
class StageWorkspace:
    """R_mR: possible positions of the tip of link m, split by the 2R base's det J sign.

    A lifted stage also keeps the start's component in R_(m-1)R x S^1 it is the projection of
    (``fiber_component``, bit-packed along the fiber), and ``evidence`` for certificates.
    ``certifiable`` is False when a lift could not place the start in a kept pair (rounding): such
    a stage, and every stage lifted from it, guides the search but proves nothing.
    """

    stage: int
    lattice: Lattice
    elbow_up: np.ndarray     # bool mask: reachable with det J >= 0 (q2 in [0, pi])
    elbow_down: np.ndarray   # bool mask: reachable with det J <= 0
    representatives: Representatives | LazyRepresentatives | None = None
    certifiable: bool = True
    evidence: dict = field(default_factory=dict)
    _packed_component: np.ndarray | None = None   # (size, size, ceil(K / 8)) uint8
    fiber_samples: int = 0
    cover: FineCover | None = None   # the set known more finely (stages/refinement), or None

    def set_fiber_component(self, pairs: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> None:
        """Keep the component, given as (rows, cols, (P, K) bool) of its pivot cells, bit-packed
        on the (size, size) lattice: 8x less memory than bools over long chains."""
        if pairs is None:
            self._packed_component, self.fiber_samples = None, 0
            return
        rows, cols, kept = pairs
        size = self.lattice.size
        self._packed_component = np.zeros((size, size, (kept.shape[1] + 7) // 8), dtype=np.uint8)
        self._packed_component[rows, cols] = np.packbits(kept, axis=1)
        self.fiber_samples = kept.shape[1]

    @property
    def fiber_component(self) -> np.ndarray | None:
        """(size, size, K) bool: the start's component of (pivot cell of link m, orientation bin
        of link m) pairs that this stage projects; None for the base stages and uncertain lifts."""
        if self._packed_component is None:
            return None
        return np.unpackbits(self._packed_component, axis=2, count=self.fiber_samples).astype(bool)

    def fiber_component_window(self, rows: slice, cols: slice) -> np.ndarray | None:
        """``fiber_component[rows, cols]``, unpacked for that window alone (the whole component
        of a 24 m arm's lattice is 600 x 600 x 64 pairs); None where there is no component."""
        if self._packed_component is None:
            return None
        return np.unpackbits(self._packed_component[rows, cols], axis=2, count=self.fiber_samples).astype(bool)

    @property
    def has_fiber_component(self) -> bool:
        return self._packed_component is not None

    def fiber_component_holds(self, cell: tuple[int, int], orientation_bin: int) -> bool:
        """Is the pair (cell, bin) in the fiber component? (a cheap look-up in the packed bits)"""
        row, col = cell
        size = self.lattice.size
        if self._packed_component is None or not (0 <= row < size and 0 <= col < size):
            return False
        byte = self._packed_component[row, col, orientation_bin // 8]
        return bool((byte >> (7 - orientation_bin % 8)) & 1)

    def clip(self, scene: Scene) -> "StageWorkspace":
        """Drop cells no tip of link m can be in: outside the chain's reach annulus
        max(0, 2 max l - sum l) <= |x| <= sum l (over links 1..m), or wholly inside an obstacle
        (grown by the link radius: the tip is a point of the arm)."""
        lengths = scene.arm.link_lengths[:self.stage]
        allowed = (self.lattice.annulus(max(0.0, 2 * max(lengths) - sum(lengths)), sum(lengths))
                   & _outside_obstacles(self.lattice, scene))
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
        """Lower bound on the distance from ``point`` to any position in the set (inf if empty);
        through the fine cover where the set has one."""
        if self.cover is not None:
            return self.cover.distance_to(point)
        centers = self.centers
        if not len(centers):
            return math.inf
        nearest = np.linalg.norm(centers - np.asarray(point, dtype=float), axis=1).min()
        return max(0.0, float(nearest) - self.lattice.cell / math.sqrt(2.0))
