"""A* on the final reduced space R_(n-1)R x S^1.

A node is a lattice cell of the last link's pivot (a position in R_(n-1)R), a bin of the last
link's absolute orientation (the S^1 fiber) and the 2R base's det J branch. Edges join
neighbouring cells (8-connected), adjacent or equal fiber bins, and det J values closer than
epsilon. Each node carries the configuration that reached it: an edge is realised by a small
damped-least-squares step of the first n-1 links (the branch-consistent lift of the pivot
displacement) plus the fiber step of link n, and it enters the graph only after its straight
joint motion is certified collision-free, so every path found is already a verified trajectory.
Near the goal the tip is pulled onto it by Newton steps of the whole chain, also certified.
"""
from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from fibration_ros.core.geometry import TWO_PI, ObstacleGeometry
from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.kinematics import damped_pseudo_inverse, det_j, joint_positions, point_jacobian
from fibration_ros.core.obstacle_union import base_distance_bound
from fibration_ros.core.verify import ArmChecker
from fibration_ros.core.work_clock import EXPANSION_SECONDS, WorkClock
from fibration_ros.stages.workspace import covering_cell

_DIRECTIONS = np.array([[math.cos(a), math.sin(a)] for a in np.arange(8) * math.pi / 4])


@dataclass(frozen=True)
class SearchSettings:
    """The reduced-space A*'s lattice, bins and limits."""

    step: float = 0.05              # pivot lattice cell and step length (m)
    orientation_bins: int = 64      # fiber bins of the last link
    det_j_epsilon: float = 0.25     # max |det J_a - det J_b| / (l1 l2) along an edge
    heuristic_weight: float = 4.0   # weighted A*: answers fast, paths need not be shortest
    max_joint_step: float = 0.3     # rad, per edge
    connect_radius: float = 0.3     # m: try to pull the tip onto the goal from this close
    max_connect_attempts: int = 300
    batch: int = 4                  # nodes expanded together: one vectorized collision batch
    heuristic_cell: float = 0.05    # m, lattice of the workspace distance heuristic


@dataclass
class SearchOutcome:
    """What one A* run found: a certified path or None, and the tree it certified."""

    path: list[np.ndarray] | None
    expansions: int
    timed_out: bool
    connect_attempts: int
    tree: tuple[np.ndarray, np.ndarray]   # every certified configuration and its parent index

    @property
    def nodes(self) -> int:
        return len(self.tree[0])


# cells a side of the heuristic's lattice at most: its Dijkstra and obstacle test run before the
# A* and look at no deadline, so long arms get coarser cells (a guide only); 0.05 m cells fit
# arms up to 6.3 m (a 24 m 4R arm's 764^2 lattice took 3.4 s, 256^2 takes about 0.1 s)
HEURISTIC_MAX_SIDE = 256


class WorkspaceDistance:
    """Geodesic distance to the goal through the free workspace, the search's heuristic.

    Dijkstra on a lattice of the plane minus the obstacles grown by the link radius, so the tip
    is drawn around obstacles instead of into them. Cells without a free path get the value of
    the nearest cell that has one plus the distance to it.
    """

    def __init__(self, obstacles: ObstacleGeometry, goal: np.ndarray, reach: float, cell: float):
        self.cell = cell = covering_cell(reach, cell, HEURISTIC_MAX_SIDE)
        self.half_extent = reach + 2 * cell
        size = int(math.ceil(2 * self.half_extent / cell))
        axis = (np.arange(size) + 0.5) * cell - self.half_extent
        xs, ys = np.meshgrid(axis, axis, indexing="ij")
        centers = np.stack([xs.ravel(), ys.ravel()], axis=1)
        free = ~obstacles.points_inside(centers) if not obstacles.empty else np.ones(len(centers), bool)
        index = np.arange(size * size).reshape(size, size)
        rows, cols, weights = [], [], []
        for dr, dc in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = index[max(0, -dr):size - max(0, dr), max(0, -dc):size - max(0, dc)]
            b = index[max(0, dr):size - max(0, -dr) or None, max(0, dc):size - max(0, -dc) or None]
            a, b = a.ravel(), b.ravel()
            both = free[a] & free[b]
            rows.append(a[both])
            cols.append(b[both])
            weights.append(np.full(both.sum(), cell * math.hypot(dr, dc)))
        graph = csr_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(size * size, size * size))
        goal_cell = np.clip(np.floor((goal + self.half_extent) / cell).astype(int), 0, size - 1)
        free_cells = np.nonzero(free)[0]
        if not len(free_cells):
            self.field = np.linalg.norm(centers - goal, axis=1).reshape(size, size)
            return
        source = index[goal_cell[0], goal_cell[1]]
        if not free[source]:
            source = free_cells[np.argmin(np.linalg.norm(centers[free_cells] - goal, axis=1))]
        field = dijkstra(graph, directed=False, indices=int(source)).reshape(size, size)
        field += np.linalg.norm(centers[source] - goal)
        unreached = ~np.isfinite(field)
        if unreached.all():
            field = np.linalg.norm(centers - goal, axis=1).reshape(size, size)
        elif unreached.any():
            gap, (near_r, near_c) = ndimage.distance_transform_edt(unreached, return_indices=True)
            field = np.where(unreached, field[near_r, near_c] + gap * cell, field)
        self.field = field

    def __call__(self, points: np.ndarray) -> np.ndarray:
        cells = np.clip(np.floor((points + self.half_extent) / self.cell).astype(int), 0, self.field.shape[0] - 1)
        return self.field[cells[..., 0], cells[..., 1]]


class ReducedSpaceSearch:
    """Weighted A* over the last pivot's lattice and the last link's orientation bins; every edge
    it keeps is a motion its checker certified."""

    def __init__(self, checker: ArmChecker, settings: SearchSettings, space: JointSpace | None = None,
                 within=None, clock: WorkClock | None = None):
        """``within``: the stage R_(n-1)R of the start's component, or None. Every configuration
        reachable from the start has its last pivot in that set (it over-approximates), so
        successors outside it are dropped without losing any reachable one. ``clock``: what
        deadlines are on (see work_clock)."""
        self.checker = checker
        self.clock = clock or WorkClock()
        self.settings = settings
        self.space = space or JointSpace(checker.scene.arm)
        self.within = within
        self.lengths = checker.lengths
        self.n = len(self.lengths)
        self.bin_width = TWO_PI / settings.orientation_bins

    def keys(self, q: np.ndarray, points: np.ndarray) -> list[tuple]:
        """Reduced-space nodes of configurations q (M, n) with joint positions (M, n+1, 2)."""
        cells = np.floor(points[:, self.n - 1] / self.settings.step).astype(int)
        bins = (((q.sum(axis=1) + math.pi) % TWO_PI) // self.bin_width).astype(int)
        branch = det_j(self.lengths[0], self.lengths[1], q[:, 1]) >= 0
        return list(zip(cells[:, 0].tolist(), cells[:, 1].tolist(), bins.tolist(), branch.tolist()))

    def heuristic_cells(self) -> int:
        """How many lattice cells ``heuristic`` builds (what it costs, before it is built)."""
        reach = float(self.lengths.sum())
        cell = covering_cell(reach, self.settings.heuristic_cell, HEURISTIC_MAX_SIDE)
        return int(math.ceil(2 * (reach + 2 * cell) / cell)) ** 2

    def heuristic(self, goal: np.ndarray) -> WorkspaceDistance:
        # the heuristic's lattice covers the reach disk plus two cells: obstacles beyond it
        # (by a bound that errs low) hold none of its centres and are not compiled
        radius = self.checker.scene.arm.link_radius
        extent = math.sqrt(2.0) * (float(self.lengths.sum()) + 3 * covering_cell(
            float(self.lengths.sum()), self.settings.heuristic_cell, HEURISTIC_MAX_SIDE)) + radius
        near = tuple(o for o in self.checker.scene.obstacles if base_distance_bound(o) <= extent)
        grown = ObstacleGeometry(near, radius)
        return WorkspaceDistance(grown, goal, float(self.lengths.sum()), self.settings.heuristic_cell)

    def run(self, start: np.ndarray, goal: np.ndarray, tolerance: float, targets: np.ndarray,
            deadline: float, heuristic: WorkspaceDistance | None = None) -> SearchOutcome:
        """Search from ``start``; ``targets`` are goal configurations to connect to when near.
        ``heuristic``: a distance field to this goal built earlier (it depends on the goal only)."""
        goal = np.asarray(goal, dtype=float)
        heuristic = heuristic or self.heuristic(goal)
        frontier = _Frontier(np.asarray(start, dtype=float), self)
        target_points = joint_positions(self.lengths, targets)[:, 1:] if len(targets) else None
        while frontier.heap:
            if not self.clock.before(deadline):
                return frontier.outcome(None, timed_out=True)
            batch = frontier.pop(self.settings.batch)
            self.clock.charge(EXPANSION_SECONDS * len(batch))
            q = np.array([frontier.configs[node] for node in batch])
            points = joint_positions(self.lengths, q)
            path = self._reached(frontier, batch, q, points, goal, tolerance, targets, target_points)
            if path is not None:
                return frontier.outcome(path)
            clear = np.array([frontier.clearances[node] for node in batch])
            origin, q_new, c_new, new_points, cost = self._successors(q, points, clear)
            frontier.push(batch, origin, q_new, c_new, new_points, cost, heuristic(new_points[:, -1]))
        return frontier.outcome(None)

    def _reached(self, frontier: "_Frontier", batch, q, points, goal, tolerance, targets,
                 target_points) -> list | None:
        """A path ending at the goal from a node of the batch: a straight motion onto a near goal
        configuration (``target_points``: their joints), the tip already within the tolerance,
        or Newton steps onto the goal."""
        settings = self.settings
        if target_points is not None:
            near = np.linalg.norm(points[:, None, 1:] - target_points[None], axis=-1).mean(axis=2)
            slot, which = np.nonzero(near < settings.connect_radius)
            if len(slot):
                # straight joint motions onto the nearest copies of the goal configurations
                ends = self.space.toward(q[slot], targets[which])
                ok = self.checker.certify_motions(q[slot], ends)
                if ok.any():
                    first = int(np.argmax(ok))
                    return frontier.path(batch[slot[first]]) + [ends[first]]
        for node, d in zip(batch, np.linalg.norm(points[:, -1] - goal, axis=1)):
            if d <= tolerance:
                return frontier.path(node)
            if d < settings.connect_radius and frontier.attempts < settings.max_connect_attempts:
                frontier.attempts += 1
                tail = self._connect(frontier.configs[node], goal, tolerance)
                if tail is not None:
                    return frontier.path(node) + tail
        return None

    def _successors(self, q: np.ndarray, points: np.ndarray, clearance: np.ndarray):
        """Certified successors of a batch of configurations q (B, n)."""
        settings, n, lengths = self.settings, self.n, self.lengths
        batch = len(q)
        # the last pivot's Jacobians w.r.t. the first n-1 joints, for the whole batch
        pseudo_inverse = damped_pseudo_inverse(point_jacobian(lengths, q, n - 1), 0.1 * settings.step / 0.05)
        proximal = np.einsum("dk,bjk->bdj", _DIRECTIONS * settings.step, pseudo_inverse)  # (B, 8, n-1)
        largest = np.abs(proximal).max(axis=2, keepdims=True)
        proximal *= np.minimum(1.0, settings.max_joint_step / np.maximum(largest, 1e-12))
        moves = np.zeros((batch, 8 * 3 + 2, n))
        moves[:, :24, :n - 1] = np.repeat(proximal, 3, axis=1)
        # keep link n's absolute orientation, then step it along the fiber
        fiber = np.tile(np.array([-1.0, 0.0, 1.0]) * self.bin_width, 8)
        moves[:, :24, n - 1] = -moves[:, :24, :n - 1].sum(axis=2) + fiber
        moves[:, 24:, n - 1] = [-self.bin_width, self.bin_width]
        candidates = (q[:, None, :] + moves).reshape(-1, n)
        origin = np.repeat(np.arange(batch), moves.shape[1])
        moves = moves.reshape(-1, n)
        l1, l2 = lengths[:2]
        keep = np.abs(det_j(l1, l2, candidates[:, 1]) - det_j(l1, l2, q[origin, 1])) < settings.det_j_epsilon * l1 * l2
        keep &= self.space.inside(candidates)   # the box is convex: a motion between inside points stays in
        if self.within is not None:
            lattice = self.within.lattice
            pivot = np.clip(lattice.index(joint_positions(lengths[:n - 1], candidates[:, :n - 1])[:, -1]), 0, lattice.size - 1)
            keep &= self.within.mask[pivot[:, 0], pivot[:, 1]]
        candidates, moves, origin = candidates[keep], moves[keep], origin[keep]
        c_new = self.checker.link_clearances(candidates)
        free = self.checker.certify_motions(q[origin], candidates, clearance[origin], c_new)
        candidates, moves, origin, c_new = candidates[free], moves[free], origin[free], c_new[free]
        new_points = joint_positions(lengths, candidates)
        cost = (np.linalg.norm(new_points[:, n - 1] - points[origin, n - 1], axis=1)
                + lengths[-1] * np.abs(moves.sum(axis=1)))
        return origin, candidates, c_new, new_points, cost

    def _connect(self, q: np.ndarray, goal: np.ndarray, tolerance: float):
        """Newton steps of the whole chain towards the goal; the certified waypoints, or None."""
        waypoints = [q]
        current = q
        for _ in range(25):
            tip = joint_positions(self.lengths, current)[-1]
            error = goal - tip
            if np.linalg.norm(error) <= 0.25 * tolerance:
                break
            step = damped_pseudo_inverse(point_jacobian(self.lengths, current, self.n), 0.02) @ error
            step *= min(1.0, 0.1 / max(np.abs(step).max(), 1e-12))
            current = current + step
            waypoints.append(current)
        else:
            return None
        if not self.space.inside(np.array(waypoints)).all():
            return None
        if len(waypoints) == 1:
            return []
        stack = np.array(waypoints)
        if not self.checker.certify_motions(stack[:-1], stack[1:]).all():
            return None
        return waypoints[1:]



class _Frontier:
    """The A*'s tree and open list: every certified configuration, its clearances, parent and
    cost, the reduced-space nodes visited, and the heap of nodes to expand."""

    def __init__(self, start: np.ndarray, search: ReducedSpaceSearch):
        self.search = search
        self.configs, self.parents, self.costs = [start], [-1], [0.0]
        self.clearances = [search.checker.link_clearances(start)[0]]
        self.visited = set(search.keys(start[None], joint_positions(search.lengths, start)[None]))
        self.counter = itertools.count()
        self.heap = [(0.0, next(self.counter), 0)]
        self.expansions = self.attempts = 0

    def pop(self, count: int) -> list[int]:
        batch = [heapq.heappop(self.heap)[2] for _ in range(min(count, len(self.heap)))]
        self.expansions += len(batch)
        return batch

    def push(self, batch, origin, q_new, c_new, new_points, cost, h) -> None:
        """The successors not yet visited (by their reduced-space node), with their costs."""
        weight = self.search.settings.heuristic_weight
        for parent_slot, q_next, c_next, step_cost, h_next, key in zip(
                origin.tolist(), q_new, c_new, cost.tolist(), h.tolist(), self.search.keys(q_new, new_points)):
            if key in self.visited:
                continue
            self.visited.add(key)
            parent = batch[parent_slot]
            self.configs.append(q_next)
            self.clearances.append(c_next)
            self.parents.append(parent)
            self.costs.append(self.costs[parent] + step_cost)
            heapq.heappush(self.heap, (self.costs[-1] + weight * h_next, next(self.counter), len(self.configs) - 1))

    def path(self, node: int) -> list[np.ndarray]:
        path = []
        while node >= 0:
            path.append(self.configs[node])
            node = self.parents[node]
        return path[::-1]

    def outcome(self, path, timed_out: bool = False) -> SearchOutcome:
        return SearchOutcome(path, self.expansions, timed_out, self.attempts,
                             (np.array(self.configs), np.array(self.parents)))
