"""A shorter answer from a found path: independent second searches (a path in another homotopy
class can be much shorter, and shortcuts cannot move a path between classes), each path ended
at whichever known goal configuration makes it shortest, then shortcut; every motion stays
certified."""
from __future__ import annotations

import time

import numpy as np

from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.work_clock import WorkClock
from fibration_ros.search.rrt_connect import BidirectionalTree

# a direct motion's retarget certifies this many cheaper endings (a longer path's: RETARGETS); each is
# a long motion with its bisection: a few give the lengths many give, none gives longer paths
# (docs/performance.md: retargets)
DIRECT_RETARGETS = 4
RETARGETS = 32
# shortcutting may take this share of the time spent finding the path (at least the minimum)
SHORTCUT_SHARE = 0.25
SHORTCUT_MIN_SECONDS = 0.01
# a second search for a shorter path gets this share of the time the first answer took
ALTERNATIVE_SHARE = 1.0
# ... and at most this long (s): where the first search was slow, a second one is rarely quick
ALTERNATIVE_MAX_SECONDS = 0.05
# independent second searches: where one keeps finding a long class of paths, two find the
# short one for a little more time (docs/performance.md: alternatives)
ALTERNATIVES = 2
# the goal configurations an alternative search roots at (the nearest to the start)
ALTERNATIVE_ROOTS = 32


def path_length(path) -> float:
    """Sum over motions of the largest joint change."""
    return float(np.abs(np.diff(np.asarray(path), axis=0)).max(axis=1).sum()) if len(path) > 1 else 0.0


class Polisher:
    """Shortens the paths of one answer search (its checker, joint space, goal configurations
    ``sampler.found``, start tree ``tree`` for shortcutting, random draws and clock)."""

    def __init__(self, checker, space: JointSpace, start: np.ndarray, sampler, tree: BidirectionalTree,
                 rng: np.random.Generator, clock: WorkClock):
        self.checker, self.space, self.start, self.sampler, self.tree = checker, space, start, sampler, tree
        self.rng, self.clock = rng, clock
        self.seconds = 0.0

    def alternative(self, deadline: float) -> list[np.ndarray] | None:
        """A second, independent bidirectional search from the start to the nearest goal
        configurations: a path in another homotopy class can be much shorter than the first
        one found, and shortcuts cannot move a path between classes."""
        repair = BidirectionalTree(self.checker, np.random.default_rng(self.rng.integers(1 << 31)), space=self.space,
                                   clock=self.clock)
        repair.add_start_nodes(self.start[None])
        found = self.sampler.found
        spread = np.abs(self.space.delta(self.start, found)).max(axis=1)
        repair.add_goals(found[np.argsort(spread)[:ALTERNATIVE_ROOTS]])
        began = time.perf_counter()
        path = repair.grow(deadline)
        self.seconds += time.perf_counter() - began
        return path

    def polish(self, path: list[np.ndarray], search_seconds: float, deadline: float) -> list[np.ndarray]:
        """The shortest of the found path and ALTERNATIVES alternative searches' paths (each
        given as long as the first search took), each retargeted and shortcut; every motion
        stays certified."""
        candidates = [path]
        if len(path) > 2:
            for _ in range(ALTERNATIVES):
                other = self.alternative(min(deadline, self.clock.now() + min(
                    ALTERNATIVE_MAX_SECONDS, ALTERNATIVE_SHARE * search_seconds)))
                candidates += [other] if other is not None else []
        shortest = None
        for candidate in candidates:
            # a direct motion was already the shortest free one of its chunk
            candidate = self.retarget(candidate, DIRECT_RETARGETS if len(candidate) == 2 else RETARGETS)
            if len(candidate) > 2:
                candidate = self.tree.shortcut(candidate, min(deadline, self.clock.now() + max(
                    SHORTCUT_MIN_SECONDS, SHORTCUT_SHARE * search_seconds) / len(candidates)))
            if shortest is None or path_length(candidate) < path_length(shortest):
                shortest = candidate
        return shortest

    def retarget(self, path: list[np.ndarray], candidates: int = RETARGETS) -> list[np.ndarray]:
        """End the path at whichever known goal configuration makes it shortest: from each
        waypoint, a straight motion onto each goal configuration (the path so far plus that
        motion's largest joint change), the cheapest few certified together. A path reaches
        the goal wherever it ends on a goal configuration, so this only shortens it."""
        path = np.array(path, dtype=float)
        goals = self.sampler.found
        if not len(goals) or len(path) < 2:
            return list(path)
        along = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
        ends = self.space.toward(path[:, None], goals[None])                  # (P, G, n)
        cost = along[:, None] + np.abs(ends - path[:, None]).max(axis=2)
        flat = np.argsort(cost, axis=None)[:candidates]
        flat = flat[cost.ravel()[flat] < along[-1] - 1e-6]
        if not len(flat):
            return list(path)
        waypoint, goal = np.divmod(flat, len(goals))
        ok = self.checker.certify_motions(path[waypoint], ends[waypoint, goal])
        if not ok.any():
            return list(path)
        best = int(np.argmax(ok))
        return list(path[:waypoint[best] + 1]) + [ends[waypoint[best], goal[best]]]

