"""The goal side of the answer search: goal configurations drawn again and again while the
search runs (``goal_sampler``), the roots they give the goal tree, each with its approach along
the last link's axis (``goal_approach``: the way out of a pocket barely wider than the link),
and the hints a complete stage chain gives the draws."""
from __future__ import annotations

import math
import time

import numpy as np

from fibration_ros.core.work_clock import DRAW_SECONDS, NEWTON_ITERATION_SECONDS, NEWTON_SECONDS, WorkClock
from fibration_ros.search.goal_approach import retraction
from fibration_ros.search.goal_sampler import GoalSampler
from fibration_ros.search.rrt_connect import BidirectionalTree
from fibration_ros.stages.workspace import StageWorkspace

MAX_GOAL_ROOTS = 4000
GOAL_HINT_CELLS = 64
# the roots of each draw that get their approach chain (the nearest to the start's arm first),
# when their last link is this close to an obstacle (m, beyond the search's margin): a link in a
# pocket or a slot; one farther from everything leaves the way it likes
APPROACH_ROOTS = 4
APPROACH_CLEARANCE = 0.02


class GoalSide:
    """Draws goal configurations for ``tree``'s goal side and roots the nearest ones in it;
    every draw's work is charged to ``clock`` (see work_clock)."""

    def __init__(self, sampler: GoalSampler, tree: BidirectionalTree, clock: WorkClock, goal, tolerance: float):
        self.sampler, self.tree, self.clock = sampler, tree, clock
        self.checker, self.space = tree.checker, tree.space
        self.arm = self.checker.scene.arm
        self.goal, self.tolerance = np.asarray(goal, dtype=float), tolerance
        self.seconds = 0.0
        self.approach_nodes = 0

    def draw(self, seeds: int, hints: np.ndarray | None, roots: int) -> np.ndarray:
        """New goal configurations; the ``roots`` whose arms lie nearest the start's join the
        goal tree (a flood of far roots would spread the goal side thin). The first draw's roots
        get their approach chains only once the straight motions onto them failed
        (``AnswerSearch.direct``), which answer most queries."""
        if len(self.sampler.found) >= MAX_GOAL_ROOTS:
            return np.zeros((0, self.arm.n))
        began = time.perf_counter()
        sampler = self.sampler
        iterations, steps = sampler.newton_iterations, sampler.newton_work
        new = sampler.draw(seeds, hints)
        self.clock.charge(DRAW_SECONDS + NEWTON_ITERATION_SECONDS * (sampler.newton_iterations - iterations)
                          + NEWTON_SECONDS * (sampler.newton_work - steps))
        self.root(new[:roots], approach=sampler.draws > 1)
        self.seconds += time.perf_counter() - began
        return new

    def root(self, goals: np.ndarray, approach: bool = True) -> None:
        """Root ``goals`` in the goal tree; with ``approach`` the first APPROACH_ROOTS of them
        get their approach chains too (``approach``)."""
        self.tree.add_goals(goals)
        if approach:
            self.approach(goals[:APPROACH_ROOTS])

    def approach(self, goals: np.ndarray) -> None:
        """Root each of ``goals`` whose last link lies within APPROACH_CLEARANCE of an obstacle
        with its approach chain (a root already in the tree is rooted again, with the chain
        hanging from it; each motion certified, a chain cut at its first uncertified one). A 2R
        arm's one proximal link cannot carry the pivot along a line: no chain."""
        if not len(goals) or self.arm.n < 3:
            return
        goals = goals[self.checker.link_clearances(goals)[:, -1] < APPROACH_CLEARANCE]
        if not len(goals):
            return
        chains, valid, iterations = retraction(self.checker.lengths, self.space, goals)
        self.clock.charge(NEWTON_ITERATION_SECONDS * iterations)
        for step in range(1, len(chains)):
            moving = np.flatnonzero(valid[step])
            if len(moving):
                valid[step, moving] = self.checker.certify_motions(chains[step - 1, moving], chains[step, moving])
            valid[step] &= valid[step - 1]
        for g in range(len(goals)):
            kept = chains[valid[:, g], g]
            self.tree.add_goal_chain(kept)
            self.approach_nodes += len(kept) - 1

    def representative_hints(self, tips: StageWorkspace) -> np.ndarray:
        rows, cols = np.nonzero(tips.mask)
        if tips.representatives is None or not len(rows):
            return np.zeros((0, self.arm.n))
        distance = np.linalg.norm(tips.lattice.centers(rows, cols) - self.goal, axis=1)
        nearest = np.argsort(distance)[:GOAL_HINT_CELLS]
        hints = tips.representative_configurations(rows[nearest], cols[nearest])
        return hints[~np.isnan(hints).any(axis=1)]

    def fiber_hints(self, tips: StageWorkspace, pivots: StageWorkspace) -> np.ndarray:
        """(pivot cell of link n, orientation bin of link n) pairs in the start's component whose
        link from the cell centre ends near the goal (the GOAL_HINT_CELLS nearest within
        ``reach``): the representative of the pivot cell (links 1..n-1) and the bin's orientation
        for link n.

        Bounded whatever the lattice: a pair's end lies within ``reach`` of the goal only if its
        pivot centre lies within the annulus |d - l_n| <= reach about the goal, so only the
        component's window around that annulus is unpacked, and only the annulus's pairs are
        measured (a 24 m arm's whole component, unpacked and sorted, took 3.8 s and a gigabyte).
        ``reach`` is the tolerance plus two cells, the tolerance counted up to 4 cells: a wider
        one changes only which hints come when fewer than GOAL_HINT_CELLS lie nearer."""
        n = self.arm.n
        if not tips.has_fiber_component or pivots.representatives is None:
            return np.zeros((0, n))
        lattice, length = pivots.lattice, self.arm.link_lengths[-1]
        cell = lattice.cell
        reach = min(self.tolerance, 4 * cell) + 2 * cell
        outer = length + reach + cell   # pivot centres beyond this from the goal are out of reach
        first = np.clip(lattice.index(self.goal - outer), 0, lattice.size)
        last = np.clip(lattice.index(self.goal + outer) + 1, 0, lattice.size)
        if not (first < last).all():
            return np.zeros((0, n))
        window = tips.fiber_component_window(slice(first[0], last[0]), slice(first[1], last[1]))
        bins = window.shape[2]
        rows, cols = np.meshgrid(np.arange(first[0], last[0]), np.arange(first[1], last[1]), indexing="ij")
        centre_distance = np.linalg.norm(lattice.centers(rows, cols) - self.goal, axis=-1)
        # 1e-9 m for the rounding of the distances: the annulus keeps every centre it should
        annulus = np.abs(centre_distance - length) <= reach + 1e-9
        in_window, k = np.nonzero(window[annulus])
        rows, cols = rows[annulus][in_window], cols[annulus][in_window]
        if not len(rows):
            return np.zeros((0, n))
        phi = -math.pi + (k + 0.5) * 2 * math.pi / bins
        centres = lattice.centers(rows, cols)
        ends = centres + length * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        distance = np.linalg.norm(ends - self.goal, axis=1)
        near = np.nonzero(distance <= reach)[0]
        nearest = near[np.argsort(distance[near])[:GOAL_HINT_CELLS]]
        proximal = pivots.representative_configurations(rows[nearest], cols[nearest])
        last_joint = phi[nearest] - proximal.sum(axis=1)
        hints = np.hstack([proximal, last_joint[:, None]])
        return hints[~np.isnan(hints).any(axis=1)]

