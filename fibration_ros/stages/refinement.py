"""Adaptive refinement: the stages made finer only where their answer is decided.

A lift's pairs (pivot cell, orientation bin) fall into three kinds at its resolution: certainly
blocked (dropped: fiber_lift's step 1), certainly free (link m+1 clears the obstacles, grown by
the pair's uncertainty, for every pivot in the closed cell and orientation in the closed bin),
and uncertain (neither). A refined lift splits, octree style, only the uncertain pairs of the
start's component: a pair of level j (cell side c / 2^j, K 2^j bins) has 8 children, its 2 x 2
sub-cells times its 2 sub-bins, each classified again by the same rule with its own (halved)
uncertainty u_j = c_j / sqrt2 + l pi / K_j. Certainly free and certainly blocked pairs stay as
they are, so the leaves of a refined lift are pairs of mixed sizes that partition the product
R_mR x S^1 (the uncovered and the blocked children left out). Splitting repeats on the new
component's uncertain leaves down to the pass's depth.

Why the refined component still holds every reachable pair (fiber_lift's invariant, with leaves
of mixed sizes). A continuous collision-free motion projects to a path (p(t), phi(t)); every
closed leaf around a point of it holds that free point, so none is certainly blocked, and its
pivot sub-cell holds p(t), a reachable tip of link m, so it is covered (below). Leaves are
closed dyadic boxes that partition the product, so near any point each covers a block of the 8
orthants around it, and orthants differing in one sign are covered by one leaf or by two sharing
a piece of a face: the leaves around a point are face-connected among themselves. A leaf is
face-adjacent to another when it shares a piece of a face with it (``_edges``: the neighbour
box of the same size, looked up as a leaf of that size or a larger one; smaller neighbours find
the larger ones), with the fiber wrapping; so the path never leaves the start's component.

Covers. A refined stage also knows its set on a lattice 2^D times finer (``FineCover``): each
leaf of the component marks the fine cells within its uncertainty of its tip (grown by a fine
cell's half-diagonal), so the fine set holds every closed fine cell around a reachable tip; the
coarse mask is their parents. The next refined lift keeps a child only when its pivot sub-cell
holds a marked fine cell: a sub-cell holding a reachable pivot holds such a cell. The base stage
of a pass is marked on the fine lattice directly (``refined_base``).

The search for an answer never reads these sets beyond the proofs; the coarse chain guides it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fibration_ros.core.geometry import TWO_PI, ObstacleGeometry
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.stages.base_stage import ARC_MARGIN, BaseOccupancy, build_base_stage
from fibration_ros.stages.fiber_lift import LiftPairs, fiber_components, lift_pairs
from fibration_ros.stages.incremental import FIRST_CHUNK, next_chunk, obstacles_within_reach
from fibration_ros.stages.workspace import FineCover, Lattice, StageWorkspace, finer_lattice

# the six face neighbours of a (row, col, bin) box
_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
# the eight children of a pair: (row, col, bin) offsets
_CHILDREN = np.array([[a, b, e] for a in (0, 1) for b in (0, 1) for e in (0, 1)])


def pair_uncertainty(cell: float, length: float, samples: int) -> float:
    """How far the tip of a pair's link can be from the tip of its centre link (pivot at the cell
    centre, orientation at the bin centre): the cell's half-diagonal + length x bin half-width."""
    return cell / math.sqrt(2.0) + length * math.pi / samples


class SparseRows:
    """Blocked orientations of one link from the cell centres of one lattice, computed on demand
    for the cells asked about and kept (sorted flat indices and their bit-packed rows): a refined
    level needs the rows of the few sub-cells it splits, not of its whole lattice."""

    def __init__(self, lattice: Lattice, side: int, length: float, samples: int, grow: float, arc_margin: float):
        self.lattice, self.side = lattice, side
        self.length, self.samples, self.grow, self.arc_margin = length, samples, grow, arc_margin
        self.keys = np.zeros(0, dtype=np.int64)
        self.packed = np.zeros((0, (samples + 7) // 8), dtype=np.uint8)
        self.computed_rows = 0

    def update(self, added, removed) -> int:
        """An obstacle change: the rows are forgotten (computed again when a pass asks), as the
        sub-cells a pass needs depend on the sets the change rebuilds anyway. Returns how many."""
        forgotten = len(self.keys)
        self.keys = np.zeros(0, dtype=np.int64)
        self.packed = np.zeros((0, self.packed.shape[1]), dtype=np.uint8)
        return forgotten

    def _known(self, index: np.ndarray) -> np.ndarray:
        if not len(self.keys):
            return np.zeros(len(index), dtype=bool)
        return self.keys[np.minimum(np.searchsorted(self.keys, index), len(self.keys) - 1)] == index

    def rows(self, obstacles, index: np.ndarray, stop: TerminationCondition = never) -> np.ndarray:
        """(len(index), K) bool for flat cell indices ``index`` (row * side + col). ``stop``:
        asked between chunks of rows sized as BlockedRows sizes them (a row among thousands of
        edges costs a millisecond); the rows finished before it said stop are kept (each
        whole), then Terminated."""
        index = np.asarray(index, dtype=np.int64)
        missing = np.unique(index[~self._known(index)])
        if len(missing):
            pivots = self.lattice.centers(missing // self.side, missing % self.side)
            near = obstacles_within_reach(obstacles, pivots, self.length, self.grow)
            geometry = ObstacleGeometry(near, self.grow, stop)
            begin, size = 0, FIRST_CHUNK
            while begin < len(missing):
                if stop():
                    raise Terminated(f"stopped after {begin} of {len(missing)} refined rows")
                began, chunk = time.perf_counter(), slice(begin, begin + size)
                self._keep(missing[chunk], geometry.blocked_orientations(
                    pivots[chunk], self.length, self.samples, arc_margin=self.arc_margin))
                begin += size
                size = next_chunk(size, time.perf_counter() - began)
        where = np.searchsorted(self.keys, index)
        return np.unpackbits(self.packed[where], axis=1, count=self.samples).astype(bool)


    def _keep(self, keys: np.ndarray, blocked: np.ndarray) -> None:
        self.computed_rows += len(keys)
        keys = np.concatenate([self.keys, keys])
        order = np.argsort(keys, kind="stable")
        self.keys = keys[order]
        self.packed = np.concatenate([self.packed, np.packbits(blocked, axis=1)])[order]


@dataclass
class Leaves:
    """Leaves of one refined level j >= 1: (rows, cols) on the lattice 2^j times finer, bins on
    the fiber of K 2^j bins, whether each is certainly free; sorted by ``key``."""

    level: int
    rows: np.ndarray
    cols: np.ndarray
    bins: np.ndarray
    free: np.ndarray
    side: int       # cells a side of the level's lattice (index arrays, see finer_lattice)
    samples: int    # bins of the level's fiber
    keys: np.ndarray = field(init=False)

    def __post_init__(self):
        keys = (self.rows * self.side + self.cols) * self.samples + self.bins
        order = np.argsort(keys)
        self.rows, self.cols, self.bins, self.free = (a[order] for a in (self.rows, self.cols, self.bins, self.free))
        self.keys = keys[order]

    def __len__(self) -> int:
        return len(self.keys)

    def find(self, rows, cols, bins) -> np.ndarray:
        """The leaf index of each (row, col, bin) of this level, -1 where none is a leaf."""
        inside = (rows >= 0) & (rows < self.side) & (cols >= 0) & (cols < self.side)
        keys = (rows * self.side + cols) * self.samples + bins % self.samples
        where = np.minimum(np.searchsorted(self.keys, keys), max(len(self.keys) - 1, 0))
        found = inside & (len(self.keys) > 0)
        if len(self.keys):
            found &= self.keys[where] == keys
        return np.where(found, where, -1)

    def without(self, drop: np.ndarray) -> "Leaves":
        keep = ~drop
        return Leaves(self.level, self.rows[keep], self.cols[keep], self.bins[keep], self.free[keep], self.side,
                      self.samples)


@dataclass
class LevelZero:
    """A refined lift's coarsest level: the lift's own pairs, which of the kept ones are
    certainly free, and which are split (no longer leaves)."""

    pairs: LiftPairs
    free: np.ndarray    # (P, K) bool
    split: np.ndarray   # (P, K) bool

    @property
    def leaves(self) -> np.ndarray:
        return self.pairs.kept & ~self.split


@dataclass
class Component:
    """The start's component over the leaves of every level: level 0 as a (P, K) bool, each
    finer level as a bool per leaf; ``count`` components in all; ``start_kept``: the start's
    own leaf was found (else, rounding: every leaf is returned, and nothing is certified)."""

    zero: np.ndarray
    finer: list[np.ndarray]
    count: int
    start_kept: bool


def _level_zero_nodes(zero: LevelZero) -> tuple[np.ndarray, np.ndarray, int]:
    """(box labels, root, node count) of the level-0 leaves: node root[label] - 1."""
    volume = zero.pairs.volume(zero.leaves)
    labels, root, _ = fiber_components(volume)
    return labels, root, int(root.max()) if len(root) else 0


def _edges(zero: LevelZero, levels: list[Leaves], labels, root, offsets: list[int]) -> np.ndarray:
    """(E, 2) node pairs of face-adjacent leaves, found from the smaller leaf of each pair: its
    same-size neighbour box is a leaf of that size or lies in a larger leaf (an ancestor box)."""
    low_row, low_col, high_row, high_col = zero.pairs.box
    samples = zero.pairs.samples
    found = [np.zeros((0, 2), dtype=np.int64)]
    for j, leaves in enumerate(levels, start=1):
        node = offsets[j] + np.arange(len(leaves))
        for face in _FACES:
            rows, cols, bins = leaves.rows + face[0], leaves.cols + face[1], (leaves.bins + face[2]) % leaves.samples
            for coarser in range(j, 0, -1):
                shift = j - coarser
                other = levels[coarser - 1].find(rows >> shift, cols >> shift, bins >> shift)
                hit = other >= 0
                found.append(np.stack([node[hit], offsets[coarser] + other[hit]], axis=1))
            r0, c0, b0 = rows >> j, cols >> j, (bins >> j) % samples
            inside = (r0 >= low_row) & (r0 <= high_row) & (c0 >= low_col) & (c0 <= high_col)
            label = np.zeros(len(node), dtype=np.int64)
            label[inside] = root[labels[r0[inside] - low_row, c0[inside] - low_col, b0[inside]]]
            hit = label > 0
            found.append(np.stack([node[hit], label[hit] - 1], axis=1))
    return np.concatenate(found)


def _start_node(zero: LevelZero, levels: list[Leaves], labels, root, offsets, start) -> int:
    """The node of the leaf holding the start's (tip of link m, orientation of link m+1), or -1."""
    point, phi = start
    lattice, samples = zero.pairs.lattice, zero.pairs.samples
    for j in range(len(levels), 0, -1):
        fine = finer_lattice(lattice, j)
        row, col = (int(v) for v in fine.index(np.asarray(point, dtype=float)))
        k = int(((phi + math.pi) % TWO_PI) // (TWO_PI / (samples << j))) % (samples << j)
        where = int(levels[j - 1].find(np.array([row]), np.array([col]), np.array([k]))[0])
        if where >= 0:
            return offsets[j] + where
    low_row, low_col, high_row, high_col = zero.pairs.box
    row, col = (int(v) for v in lattice.index(np.asarray(point, dtype=float)))
    k = int(((phi + math.pi) % TWO_PI) // (TWO_PI / samples)) % samples
    if not (low_row <= row <= high_row and low_col <= col <= high_col):
        return -1
    return int(root[labels[row - low_row, col - low_col, k]]) - 1


def start_component(zero: LevelZero, levels: list[Leaves], start) -> Component:
    """The start's component over the leaves of every level (face adjacency across sizes, the
    fiber wrapping at every level)."""
    labels, root, count0 = _level_zero_nodes(zero)
    offsets = [0, count0]
    for leaves in levels:
        offsets.append(offsets[-1] + len(leaves))
    edges = _edges(zero, levels, labels, root, offsets)
    total = offsets[-1]
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(total, total))
    _, component = connected_components(graph, directed=False)
    used = np.concatenate([np.unique(root[labels[labels > 0]]) - 1, np.arange(count0, total)])
    count = len(np.unique(component[used]))
    start = _start_node(zero, levels, labels, root, offsets, start)
    pairs = zero.pairs
    low_row, low_col, _, _ = pairs.box
    level0 = root[labels[pairs.rows - low_row, pairs.cols - low_col]] - 1   # (P, K), -1 off the leaves
    if start < 0:
        return Component(zero.leaves, [np.ones(len(leaves), dtype=bool) for leaves in levels], count, False)
    target = component[start]
    zero_in = (level0 >= 0) & (component[np.maximum(level0, 0)] == target)
    finer = [component[offsets[j]:offsets[j + 1]] == target for j in range(1, len(offsets) - 1)]
    return Component(zero_in, finer, count, True)


def _covered(previous: StageWorkspace, level: int) -> np.ndarray:
    """Which cells of the lattice 2^level times finer may hold a pivot: those holding a marked
    cell of the previous stage's fine cover, or every sub-cell of its coarse cells."""
    cover = previous.cover
    if cover is not None and cover.level >= level:
        return cover.at_level(level)
    coarse = previous.mask if cover is None else cover.at_level(cover.level)
    factor = 1 << (level - (0 if cover is None else cover.level))
    return np.repeat(np.repeat(coarse, factor, axis=0), factor, axis=1)


def _rows(caches: dict, lattice: Lattice, side: int, length: float, samples: int, grow: float,
          arc_margin: float) -> SparseRows:
    key = ("refined", lattice, samples, length, grow, arc_margin)
    if key not in caches:
        caches[key] = SparseRows(lattice, side, length, samples, grow, arc_margin)
    return caches[key]


@dataclass
class Split:
    """What splitting one level's uncertain leaves gave: the children kept (a new level of
    leaves) and how many were blocked or not covered."""

    leaves: Leaves
    blocked: int
    uncovered: int
    rows_computed: int
    sub_cells: int    # distinct sub-cells classified (each one's rows, computed or cached)


def split_leaves(scene: Scene, previous: StageWorkspace, length: float, samples: int, rows, cols, bins,
                 level: int, caches: dict, stop: TerminationCondition = never) -> Split:
    """The children at ``level`` of the pairs (rows, cols, bins) of level - 1: 2 x 2 sub-cells
    times 2 sub-bins each; those whose sub-cell holds no possible pivot are left out, the rest
    classified with their own uncertainty (certainly blocked ones left out too)."""
    lattice = previous.lattice
    fine, side, fine_samples = finer_lattice(lattice, level), lattice.size << level, samples << level
    rows = (2 * rows[:, None] + _CHILDREN[None, :, 0]).ravel()
    cols = (2 * cols[:, None] + _CHILDREN[None, :, 1]).ravel()
    bins = (2 * bins[:, None] + _CHILDREN[None, :, 2]).ravel()
    covered = _covered(previous, level)[rows, cols]
    rows, cols, bins = rows[covered], cols[covered], bins[covered]
    uncertainty = pair_uncertainty(fine.cell, length, fine_samples)
    radius = scene.arm.link_radius
    blocked_rows = _rows(caches, fine, side, length, fine_samples, radius - uncertainty, ARC_MARGIN)
    touching_rows = _rows(caches, fine, side, length, fine_samples, radius + uncertainty, 0.0)
    before = blocked_rows.computed_rows + touching_rows.computed_rows
    cells, where = np.unique(rows * side + cols, return_inverse=True)
    blocked = blocked_rows.rows(scene.obstacles, cells, stop)[where, bins]
    touching = touching_rows.rows(scene.obstacles, cells, stop)[where, bins]
    kept = ~blocked
    leaves = Leaves(level, rows[kept], cols[kept], bins[kept], ~touching[kept], side, fine_samples)
    return Split(leaves, int(np.count_nonzero(blocked)), int(np.count_nonzero(~covered)),
                 blocked_rows.computed_rows + touching_rows.computed_rows - before, len(cells))


def mark_disks(fine: Lattice, side: int, points: np.ndarray, uncertainty: float) -> np.ndarray:
    """(side, side) bool: the cells of ``fine`` meeting disk(x, uncertainty) for some x in the cell
    holding one of ``points`` (``Lattice.mark_cells``' rule: centres within the uncertainty plus
    sqrt2 cells of that cell's centre), by a distance transform on the points' window. Points
    beyond the lattice fold onto its border cells (their disks reach no farther inside)."""
    mask = np.zeros((side, side), dtype=bool)
    if not len(points):
        return mask
    index = np.clip(fine.index(points), 0, side - 1)
    radius = uncertainty / fine.cell + math.sqrt(2.0)
    reach = int(math.floor(radius)) + 1
    low = np.maximum(index.min(axis=0) - reach, 0)
    high = np.minimum(index.max(axis=0) + reach + 1, side)
    landed = np.ones((high[0] - low[0], high[1] - low[1]), dtype=bool)
    landed[index[:, 0] - low[0], index[:, 1] - low[1]] = False
    near = ndimage.distance_transform_edt(landed) <= radius + 1e-9
    mask[low[0]:high[0], low[1]:high[1]] = near
    return mask


def _tips(lattice: Lattice, level: int, rows, cols, bins, length: float, samples: int) -> np.ndarray:
    centres = finer_lattice(lattice, level).centers(rows, cols)
    phi = -math.pi + (bins + 0.5) * TWO_PI / (samples << level)
    return centres + length * np.stack([np.cos(phi), np.sin(phi)], axis=-1)


def _clip_fine(scene: Scene, stage: int, fine: Lattice, side: int, mask: np.ndarray) -> np.ndarray:
    """``StageWorkspace.clip`` on the fine lattice (its masks padded to ``side``)."""
    probe = StageWorkspace(stage, fine, mask[:fine.size, :fine.size].copy(), np.zeros((fine.size, fine.size), bool))
    clipped = np.zeros_like(mask)
    clipped[:fine.size, :fine.size] = probe.clip(scene).elbow_up
    return clipped


def coarse_mask(fine_mask: np.ndarray, level: int) -> np.ndarray:
    """The coarse cells holding a marked cell of a mask 2^level times finer."""
    factor = 1 << level
    side = fine_mask.shape[0] // factor
    return fine_mask.reshape(side, factor, side, factor).any(axis=(1, 3))


@dataclass
class RefinedLiftStats:
    """The work a refined lift did: leaves split and rows computed per level (the work clock's
    measure of it), and the leaves of its component per level."""

    split: list[int] = field(default_factory=list)
    blocked: list[int] = field(default_factory=list)
    rows_computed: int = 0
    sub_cells: int = 0
    level_zero_pairs: int = 0
    component_leaves: list[int] = field(default_factory=list)


class AdaptiveLift:
    """Lift R_mR (``previous``, with or without a fine cover) by link m+1 and refine it down to
    ``depth``: at each level the uncertain leaves of the start's component are split (see the
    module docstring); the result is projected onto the lattice 2^depth times finer."""

    def __init__(self, scene: Scene, previous: StageWorkspace, samples: int, start, depth: int, caches: dict,
                 may_split=None, stop: TerminationCondition = never):
        """``start``: the start's (tip of link m, absolute orientation of link m+1);
        ``may_split(count)``: whether splitting that many pairs is still affordable (None:
        always); a level not split leaves the stage as refined as it got. ``stop``: the
        termination condition, asked between chunks of rows and levels (Terminated: no stage)."""
        self.scene, self.previous, self.samples, self.start, self.depth = scene, previous, samples, start, depth
        self.caches, self.may_split, self.stop = caches, may_split, stop
        self.length = scene.arm.link_lengths[previous.stage]
        self.stats = RefinedLiftStats()

    def _level_zero(self) -> LevelZero:
        scene, previous, samples = self.scene, self.previous, self.samples
        pairs = lift_pairs(scene, previous, samples, self.caches, self.stop)
        lattice = pairs.lattice
        grow = scene.arm.link_radius + pairs.uncertainty
        touching = _rows(self.caches, lattice, lattice.size, pairs.length, samples, grow, 0.0).rows(
            scene.obstacles, pairs.rows * lattice.size + pairs.cols, self.stop)
        self.stats.level_zero_pairs = int(pairs.kept.size)
        return LevelZero(pairs, pairs.kept & ~touching, np.zeros_like(pairs.kept))

    def _split(self, zero: LevelZero, levels: list[Leaves], component: Component, level: int) -> bool:
        """Split the uncertain leaves of ``component`` at level - 1 into a new level (False when
        ``may_split`` says it costs too much, or none is left to split)."""
        if level == 1:
            p, k = np.nonzero(component.zero & ~zero.free)
            count = len(p)
        else:
            leaves = levels[level - 2]
            chosen = component.finer[level - 2] & ~leaves.free
            count = int(np.count_nonzero(chosen))
        if not count or (self.may_split is not None and not self.may_split(count)):
            return False
        if level == 1:
            zero.split[p, k] = True
            rows, cols, bins = zero.pairs.rows[p], zero.pairs.cols[p], k
        else:
            rows, cols, bins = leaves.rows[chosen], leaves.cols[chosen], leaves.bins[chosen]
            levels[level - 2] = leaves.without(chosen)
        if self.stop():
            raise Terminated(f"stopped refining R_{self.previous.stage + 1}R before its level {level}")
        split = split_leaves(self.scene, self.previous, self.length, self.samples, rows, cols, bins, level,
                             self.caches, self.stop)
        levels.append(split.leaves)
        self.stats.split.append(len(rows))
        self.stats.blocked.append(split.blocked)
        self.stats.rows_computed += split.rows_computed
        self.stats.sub_cells += split.sub_cells
        return True

    def run(self) -> StageWorkspace:
        zero = self._level_zero()
        levels: list[Leaves] = []
        component = start_component(zero, levels, self.start)
        for level in range(1, self.depth + 1):
            if not component.start_kept or not self._split(zero, levels, component, level):
                break
            component = start_component(zero, levels, self.start)
        self.stats.component_leaves = [int(np.count_nonzero(component.zero))] + [
            int(np.count_nonzero(c)) for c in component.finer]
        return self._stage(zero, levels, component)

    def _fine_masks(self, zero: LevelZero, levels: list[Leaves], component: Component):
        """The fine masks (elbow up, elbow down) of the component's tips."""
        previous, lattice = self.previous, self.previous.lattice
        fine, side = finer_lattice(lattice, self.depth), lattice.size << self.depth
        masks = []
        for branch in (previous.elbow_up, previous.elbow_down):
            mask = np.zeros((side, side), dtype=bool)
            p, k = np.nonzero(component.zero & branch[zero.pairs.rows, zero.pairs.cols][:, None])
            tips = _tips(lattice, 0, zero.pairs.rows[p], zero.pairs.cols[p], k, self.length, self.samples)
            mask |= mark_disks(fine, side, tips, zero.pairs.uncertainty)
            for j, (leaves, inside) in enumerate(zip(levels, component.finer), start=1):
                chosen = inside & branch[leaves.rows >> j, leaves.cols >> j]
                tips = _tips(lattice, j, leaves.rows[chosen], leaves.cols[chosen], leaves.bins[chosen],
                             self.length, self.samples)
                mask |= mark_disks(fine, side, tips, pair_uncertainty(fine.cell * (1 << (self.depth - j)),
                                                                      self.length, self.samples << j))
            masks.append(_clip_fine(self.scene, previous.stage + 1, fine, side, mask))
        return masks

    def _coarse_pairs(self, zero: LevelZero, levels: list[Leaves], component: Component) -> np.ndarray:
        """(P, K): the level-0 pairs the component holds, itself or through a finer leaf."""
        pairs = zero.pairs
        held = component.zero.copy()
        where = np.full((pairs.lattice.size, pairs.lattice.size), -1, dtype=np.int64)
        where[pairs.rows, pairs.cols] = np.arange(len(pairs.rows))
        for j, (leaves, inside) in enumerate(zip(levels, component.finer), start=1):
            held[where[leaves.rows[inside] >> j, leaves.cols[inside] >> j], leaves.bins[inside] >> j] = True
        return held

    def _stage(self, zero: LevelZero, levels: list[Leaves], component: Component) -> StageWorkspace:
        up, down = self._fine_masks(zero, levels, component)
        previous, lattice = self.previous, self.previous.lattice
        stage = StageWorkspace(previous.stage + 1, lattice, coarse_mask(up, self.depth), coarse_mask(down, self.depth),
                               certifiable=previous.certifiable and component.start_kept,
                               cover=FineCover(lattice, self.depth, up | down))
        held = self._coarse_pairs(zero, levels, component)
        stage.set_fiber_component((zero.pairs.rows, zero.pairs.cols, held) if component.start_kept else None)
        stats = self.stats
        deepest = max((j for j, n in enumerate(stats.component_leaves) if n), default=0)
        stage.evidence = {"components": component.count, "component_cells": int(np.count_nonzero(held.any(axis=1))),
                          "component_pairs": int(np.count_nonzero(held)), "start_pair_kept": component.start_kept,
                          "refined_depth": deepest, "depth_allowed": self.depth,
                          "component_leaves_by_depth": stats.component_leaves,
                          "split_by_depth": stats.split, "blocked_children_by_depth": stats.blocked}
        return stage


def _padded(mask: np.ndarray, side: int) -> np.ndarray:
    padded = np.zeros((side, side), dtype=bool)
    padded[:mask.shape[0], :mask.shape[1]] = mask
    return padded


def refined_base(scene: Scene, occupancy: BaseOccupancy, start_cell, lattice: Lattice,
                 depth: int) -> list[StageWorkspace] | None:
    """R_1R and R_2R of the start's component of ``occupancy`` (a finer base grid) marked on the
    lattice 2^depth times finer than ``lattice`` (``build_base_stage`` on it: its disks hold every
    reachable elbow and tip), as stages of ``lattice`` with that fine cover; None when the start's
    cell is blocked."""
    fine, side = finer_lattice(lattice, depth), lattice.size << depth
    base = build_base_stage(scene, occupancy, start_cell, fine)
    if base is None:
        return None
    stages = []
    for workspace in (base.r1, base.r2):
        up, down = _padded(workspace.elbow_up, side), _padded(workspace.elbow_down, side)
        stages.append(StageWorkspace(workspace.stage, lattice, coarse_mask(up, depth), coarse_mask(down, depth),
                                     cover=FineCover(lattice, depth, up | down)))
    stages[1].evidence = {"components": int(np.count_nonzero(np.unique(occupancy.components))),
                          "component_cells": base.cell_count, "base_grid": occupancy.grid, "refined_depth": depth}
    return stages


class RefinedChain:
    """One start's stages refined to ``depth`` (a refinement pass): the base stage on a finer
    grid marked on the lattice 2^depth times finer, then each lift refined where uncertain
    (``AdaptiveLift``), each from the refined stage before it; built a stage at a time, so a
    proof stops the pass early. ``coarse``: the same start's chain (``StageChain``), for the
    start's tips and orientations."""

    def __init__(self, scene: Scene, coarse, occupancy: BaseOccupancy, depth: int, caches: dict, may_split=None,
                 stop: TerminationCondition = never):
        self.scene, self.coarse, self.occupancy, self.depth, self.caches = scene, coarse, occupancy, depth, caches
        self.may_split, self.stop = may_split, stop
        self.stages: list[StageWorkspace] = []
        self.lift_stats: dict[int, RefinedLiftStats] = {}
        self.start_lost = False

    @property
    def built(self) -> int:
        return len(self.stages)

    def get(self, m: int) -> StageWorkspace | None:
        """Refined stage m (building the stages before it first); None when the start's base
        cell is blocked at the finer grid (rounding: claim nothing)."""
        if not self.stages and not self.start_lost:
            start = self.coarse.start_configuration
            cell = self.occupancy.cell_of(float(start[0]), float(start[1]))
            base = refined_base(self.scene, self.occupancy, cell, self.coarse.lattice, self.depth)
            self.start_lost = base is None
            self.stages = base or []
        while not self.start_lost and self.built < m:
            previous = self.stages[-1]
            lift = AdaptiveLift(self.scene, previous, self.coarse.samples, self.coarse.start_point(previous.stage),
                                self.depth, self.caches, self.may_split, self.stop)
            self.stages.append(lift.run())
            self.lift_stats[previous.stage + 1] = lift.stats
        return None if self.start_lost else self.stages[m - 1]
