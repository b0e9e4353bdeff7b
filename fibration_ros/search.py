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
import time
from dataclasses import dataclass

import numpy as np

from .geometry import TWO_PI
from .kinematics import damped_pseudo_inverse, joint_positions, point_jacobian
from .verify import ArmChecker

_DIRECTIONS = np.array([[math.cos(a), math.sin(a)] for a in np.arange(8) * math.pi / 4])


@dataclass(frozen=True)
class SearchSettings:
    step: float = 0.05              # pivot lattice cell and step length (m)
    orientation_bins: int = 64      # fiber bins of the last link
    det_j_epsilon: float = 0.25     # max |det J_a - det J_b| / (l1 l2) along an edge
    heuristic_weight: float = 2.0   # weighted A*: answers fast, paths need not be shortest
    max_joint_step: float = 0.3     # rad, per edge
    connect_radius: float = 0.3     # m: try to pull the tip onto the goal from this close
    max_connect_attempts: int = 300


@dataclass
class SearchOutcome:
    path: list[np.ndarray] | None
    expansions: int
    nodes: int
    timed_out: bool
    connect_attempts: int


class ReducedSpaceSearch:
    def __init__(self, checker: ArmChecker, settings: SearchSettings):
        self.checker = checker
        self.settings = settings
        self.lengths = checker.lengths
        self.n = len(self.lengths)
        self.bin_width = TWO_PI / settings.orientation_bins

    def keys(self, q: np.ndarray, points: np.ndarray) -> list[tuple]:
        """Reduced-space nodes of configurations q (M, n) with joint positions (M, n+1, 2)."""
        cells = np.floor(points[:, self.n - 1] / self.settings.step).astype(int)
        bins = (((q.sum(axis=1) + math.pi) % TWO_PI) // self.bin_width).astype(int)
        branch = np.sin(q[:, 1]) >= 0
        return list(zip(cells[:, 0].tolist(), cells[:, 1].tolist(), bins.tolist(), branch.tolist()))

    def run(self, start: np.ndarray, goal: np.ndarray, tolerance: float, deadline: float) -> SearchOutcome:
        settings = self.settings
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        configs = [start]
        clearances = [self.checker.link_clearances(start)[0]]
        parents = [-1]
        costs = [0.0]
        points = joint_positions(self.lengths, start)
        visited = set(self.keys(start[None], points[None]))
        counter = itertools.count()
        heap = [(np.linalg.norm(points[-1] - goal), next(counter), 0)]
        expansions = attempts = 0
        while heap:
            if expansions % 32 == 0 and time.monotonic() > deadline:
                return SearchOutcome(None, expansions, len(configs), True, attempts)
            _, _, node = heapq.heappop(heap)
            expansions += 1
            q = configs[node]
            points = joint_positions(self.lengths, q)
            distance = float(np.linalg.norm(points[-1] - goal))
            if distance <= tolerance:
                return SearchOutcome(self._path(configs, parents, node), expansions, len(configs), False, attempts)
            if distance < settings.connect_radius and attempts < settings.max_connect_attempts:
                attempts += 1
                tail = self._connect(q, clearances[node], goal, tolerance)
                if tail is not None:
                    return SearchOutcome(self._path(configs, parents, node) + tail, expansions,
                                         len(configs), False, attempts)
            for q_new, c_new, tip, cost, key in self._successors(q, points, clearances[node]):
                if key in visited:
                    continue
                visited.add(key)
                configs.append(q_new)
                clearances.append(c_new)
                parents.append(node)
                costs.append(costs[node] + cost)
                h = float(np.linalg.norm(tip - goal))
                heapq.heappush(heap, (costs[-1] + settings.heuristic_weight * h, next(counter), len(configs) - 1))
        return SearchOutcome(None, expansions, len(configs), False, attempts)

    def _successors(self, q: np.ndarray, points: np.ndarray, clearance: np.ndarray):
        settings, n = self.settings, self.n
        jacobian = point_jacobian(self.lengths, q, n - 1)
        pseudo_inverse = damped_pseudo_inverse(jacobian, damping=0.1 * settings.step / 0.05)
        proximal = (_DIRECTIONS * settings.step) @ pseudo_inverse.T          # (8, n-1)
        largest = np.abs(proximal).max(axis=1, keepdims=True)
        proximal *= np.minimum(1.0, settings.max_joint_step / np.maximum(largest, 1e-12))
        fiber_steps = np.array([-1.0, 0.0, 1.0]) * self.bin_width
        moves = np.zeros((8 * 3 + 2, n))
        moves[:24, :n - 1] = np.repeat(proximal, 3, axis=0)
        # keep link n's absolute orientation, then step it along the fiber
        moves[:24, n - 1] = -moves[:24, :n - 1].sum(axis=1) + np.tile(fiber_steps, 8)
        moves[24:, n - 1] = [-self.bin_width, self.bin_width]
        candidates = q + moves
        l1l2 = self.lengths[0] * self.lengths[1]
        branch_ok = np.abs(l1l2 * (np.sin(candidates[:, 1]) - math.sin(q[1]))) < settings.det_j_epsilon * l1l2
        candidates, moves = candidates[branch_ok], moves[branch_ok]
        if not len(candidates):
            return ()
        c_new = self.checker.link_clearances(candidates)
        free = self.checker.certify_motions(np.repeat(q[None], len(candidates), axis=0), candidates,
                                            np.repeat(clearance[None], len(candidates), axis=0), c_new)
        candidates, moves = candidates[free], moves[free]
        new_points = joint_positions(self.lengths, candidates)
        cost = (np.linalg.norm(new_points[:, n - 1] - points[n - 1], axis=1)
                + self.lengths[-1] * np.abs(moves.sum(axis=1)))
        return zip(candidates, c_new[free], new_points[:, -1], cost, self.keys(candidates, new_points))

    def _connect(self, q: np.ndarray, clearance: np.ndarray, goal: np.ndarray, tolerance: float):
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
        if len(waypoints) == 1:
            return []
        stack = np.array(waypoints)
        if not self.checker.certify_motions(stack[:-1], stack[1:]).all():
            return None
        return waypoints[1:]

    @staticmethod
    def _path(configs, parents, node) -> list[np.ndarray]:
        path = []
        while node >= 0:
            path.append(configs[node])
            node = parents[node]
        return path[::-1]
