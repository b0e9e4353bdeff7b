"""The feasible side of one query, run in slices between the stage lifts.

``AnswerSearch`` keeps its state across slices: the goal configurations drawn so far (new ones
join the goal tree while the search runs), the bidirectional joint-space tree, and the
reduced-space A*'s certified nodes (merged into the start side). The planner calls, cheapest
first: ``direct`` (one straight joint motion onto a goal configuration), ``grow`` slices (the
bidirectional search, drawing more goal configurations as it goes), ``guide`` once a stage chain
is complete (stage representatives near the goal, and the lift's fiber component where it
exists, seed new goal configurations), and ``reduced`` (A* on R_(n-1)R x S^1 inside the start's
stage set). Every path it returns is made of certified motions inside the joint limits.
"""
from __future__ import annotations

import time

import numpy as np

from fibration_ros.search.goal_sampler import GoalSampler, JointGoalSampler, PoseGoalSampler
from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.kinematics import tip_position
from fibration_ros.search.goal_side import APPROACH_ROOTS, GoalSide
from fibration_ros.search.polish import RETARGETS, Polisher
from fibration_ros.search.rrt_connect import BidirectionalTree
from fibration_ros.search.reduced_space import ReducedSpaceSearch, SearchSettings
from fibration_ros.core.verify import ArmChecker
from fibration_ros.core.work_clock import HEURISTIC_CELL_SECONDS, MeteredChecker, WorkClock
from fibration_ros.stages.workspace import StageWorkspace

# the first draw's Newton seeds (the start with k joints held, the start and noise around it,
# random ones): enough for the family and trapped scenes' one straight motion, in half the draw
# of twice as many (docs/performance.md: goal draws)
FIRST_DRAW_SEEDS = 48
DRAW_SEEDS = 24
# goal-tree roots from the first draw and from each later one (the nearest to the start's arm)
FIRST_ROOTS = 16
LATER_ROOTS = 4
# one goal draw per this much growing (nominal s, see work_clock): roots keep joining without
# starving the trees (docs/performance.md: goal draws)
DRAW_EVERY = 0.06
# straight motions from the start are certified in chunks of these sizes, shortest first
DIRECT_CHUNKS = (4, 12, 48, 10 ** 6)
# the A* tries the goal configurations whose arms lie nearest the start's
A_STAR_TARGETS = 64


class AnswerSearch:
    """The feasible side of a query, resumable in slices: a direct motion, the bidirectional tree,
    the stage-guided seeds and the reduced-space A*. Every path it returns is made of motions its
    checker certified; the planner verifies it again before answering. Every deadline it takes
    is on ``clock``, which its work is charged to (see work_clock): the same query, seed and
    schedule give the same path."""

    def __init__(self, checker: ArmChecker, goal, tolerance: float, start: np.ndarray, seed: int = 0,
                 heuristics: dict | None = None, target=None, clock: WorkClock | None = None):
        """``goal``, ``tolerance``: the tip point the search steers to (for a pose or joint goal,
        its tip relaxation: ``Query.tip_relaxation``); ``target``: the Query whose goal the
        search must end in when that is a pose or a joint goal (its goal configurations satisfy
        it, and so does every path's end, which is one of them)."""
        self.clock = clock or WorkClock()
        checker = MeteredChecker(checker, self.clock)
        self.checker = checker
        self.arm = checker.scene.arm
        self.space = JointSpace(self.arm)
        self.goal = np.asarray(goal, dtype=float)
        self.tolerance = tolerance
        self.start = np.asarray(start, dtype=float)
        self.rng = np.random.default_rng(seed)
        self.kind = "point" if target is None else target.kind
        reached = None if target is None else (lambda q: target.reached(self.arm, q))   # the answer's own test
        if self.kind == "pose":
            self.sampler = PoseGoalSampler(checker, self.space, target.goal, target.goal_tolerance, target.goal_theta,
                                           target.goal_orientation_tolerance, self.start, self.rng, reached)
        elif self.kind == "joints":
            self.sampler = JointGoalSampler(checker, self.space, target.goal_joints, target.goal_joint_tolerance,
                                            self.start, self.rng, self.goal, tolerance, reached)
        else:
            self.sampler = GoalSampler(checker, self.space, self.goal, tolerance, self.start, self.rng)
        self.repair = BidirectionalTree(checker, self.rng, space=self.space, clock=self.clock)
        self.repair.add_start_nodes(self.start[None])
        self.goals = GoalSide(self.sampler, self.repair, self.clock, self.goal, tolerance)
        self.polisher = Polisher(checker, self.space, self.start, self.sampler, self.repair, self.rng, self.clock)
        self.heuristics = {} if heuristics is None else heuristics
        self._grown_since_draw = 0.0
        self.seconds = {"grow": 0.0, "reduced": 0.0}
        self.a_star = {"runs": 0, "expansions": 0}
        self.direct_tried = 0

    def _draw_goals(self, seeds: int, hints: np.ndarray | None = None, roots: int = LATER_ROOTS) -> np.ndarray:
        self._grown_since_draw = 0.0
        return self.goals.draw(seeds, hints, roots)

    def direct(self) -> list[np.ndarray] | None:
        """The cheapest answer: one straight joint motion from the start onto a goal configuration."""
        new = self._draw_goals(FIRST_DRAW_SEEDS, roots=FIRST_ROOTS)
        path = self._direct(new)
        if path is None:
            self.goals.approach(new[:APPROACH_ROOTS])   # the tree will grow from them: the way out
        return path

    def _direct(self, targets: np.ndarray) -> list[np.ndarray] | None:
        if not len(targets):
            return None
        began = time.perf_counter()
        ends = self.space.toward(self.start, targets)
        # the shortest motions first, in growing chunks: a free one usually comes early, and a
        # long blocked motion costs many bisection rounds (easy 100R: 0.42 s for all 77 at once)
        weights = np.cumsum(self.arm.link_lengths[::-1])[::-1]
        ends = ends[np.argsort(np.abs(ends - self.start) @ weights)]
        first = 0
        for size in DIRECT_CHUNKS:
            chunk = ends[first:first + size]
            if not len(chunk):
                break
            first += len(chunk)
            self.direct_tried += len(chunk)
            ok = self.checker.certify_motions(np.repeat(self.start[None], len(chunk), axis=0), chunk)
            if ok.any():
                self.seconds["grow"] += time.perf_counter() - began
                # of the chunk's free motions, the shortest (largest joint change): retarget
                # then rarely finds a shorter one, and it is told so (DIRECT_RETARGETS)
                free = np.flatnonzero(ok)
                return [self.start, chunk[free[np.argmin(np.abs(chunk[free] - self.start).max(axis=1))]]]
        self.seconds["grow"] += time.perf_counter() - began
        return None

    # ---- slices --------------------------------------------------------------------------------
    def grow(self, deadline: float) -> list[np.ndarray] | None:
        """Grow the bidirectional tree until ``deadline``, drawing new goal roots as it goes."""
        clock = self.clock
        while clock.before(deadline):
            if self._grown_since_draw >= DRAW_EVERY or not len(self.sampler.found):
                self._draw_goals(DRAW_SEEDS)
            began, work_began = time.perf_counter(), clock.now()
            path = self.repair.grow(min(deadline, clock.now() + DRAW_EVERY))
            self.seconds["grow"] += time.perf_counter() - began
            self._grown_since_draw += clock.now() - work_began
            if path is not None:
                return path
        return None

    def guide(self, tips: StageWorkspace, pivots: StageWorkspace | None) -> list[np.ndarray] | None:
        """Seed goal configurations from what the complete stage chain knows: representatives
        of the tip cells nearest the goal, and, where the lift keeps the start's fiber component,
        (pivot cell, orientation) pairs of it whose link lands on the goal. Guides only: every
        configuration they yield is checked like any other."""
        hints = [self.representative_hints(tips)]
        if pivots is not None:
            hints.append(self.goals.fiber_hints(tips, pivots))
        hints = np.vstack(hints)
        new = self._draw_goals(len(hints) + DRAW_SEEDS // 2, hints, roots=FIRST_ROOTS)
        return self._direct(new)

    def representative_hints(self, tips: StageWorkspace) -> np.ndarray:
        return self.goals.representative_hints(tips)

    def reduced(self, resolution, seconds: float, deadline: float,
                within: StageWorkspace | None) -> list[np.ndarray] | None:
        """A* on R_(n-1)R x S^1 inside the start's stage set for ``seconds`` (after its heuristic
        is built; not past ``deadline``); its certified tree joins the start side of the
        bidirectional search either way. Point goals only: its paths end wherever the tip
        reaches the goal point, which need not satisfy a pose or a joint goal."""
        if self.kind != "point":
            return None
        began = time.perf_counter()
        settings = SearchSettings(step=resolution.search_step, orientation_bins=resolution.orientation_bins)
        search = ReducedSpaceSearch(self.checker, settings, self.space, within, self.clock)
        key = (tuple(self.goal), settings.heuristic_cell, self.checker.scene.arm.link_radius)
        heuristic = self.heuristics.get(key)
        cost = HEURISTIC_CELL_SECONDS * search.heuristic_cells()
        if heuristic is None and not self.clock.wall_fits(cost):
            return None   # it looks at no deadline while it is built
        self.clock.charge(cost)   # built now or kept from an earlier query: the same schedule
        if heuristic is None:
            if len(self.heuristics) >= 8:
                self.heuristics.pop(next(iter(self.heuristics)))
            heuristic = self.heuristics[key] = search.heuristic(self.goal)
        found = self.sampler.found
        if len(found) > A_STAR_TARGETS:
            spread = np.abs(self.space.delta(self.start, found)).sum(axis=1)
            found = found[np.argsort(spread)[:A_STAR_TARGETS]]
        deadline = min(deadline, self.clock.now() + seconds)
        outcome = search.run(self.start, self.goal, self.tolerance, found, deadline, heuristic)
        configs, parents = outcome.tree
        if len(configs) > 1:
            self.repair.add_start_nodes(configs[1:], np.where(parents[1:] > 0, parents[1:] - 1, -1))
        self.a_star["runs"] += 1
        self.a_star["expansions"] += outcome.expansions
        self.seconds["reduced"] += time.perf_counter() - began
        return outcome.path

    def polish(self, path: list[np.ndarray], search_seconds: float, deadline: float) -> list[np.ndarray]:
        """``Polisher.polish``: the shortest of the path and independent alternatives, retargeted
        and shortcut."""
        return self.polisher.polish(path, search_seconds, deadline)

    def retarget(self, path: list[np.ndarray], candidates: int = RETARGETS) -> list[np.ndarray]:
        return self.polisher.retarget(path, candidates)

    # ---- reporting -----------------------------------------------------------------------------
    def summary(self) -> dict:
        start_side = self.repair.start_nodes
        closest = float(np.linalg.norm(tip_position(self.arm.link_lengths, start_side) - self.goal, axis=1).min())
        return {"goal_configurations": len(self.sampler.found), "goal_seeds": self.sampler.seeds_tried,
                "goal_branches": self.sampler.branches, "direct_motions": self.direct_tried,
                "start_tree_nodes": len(start_side), "goal_tree_nodes": self.repair.sides[1].size,
                "closest_tip_distance": closest, "a_star": dict(self.a_star),
                "approach_nodes": self.goals.approach_nodes,
                "time_s": {"goals": round(self.goals.seconds, 4),
                           **{k: round(v, 4) for k, v in self.seconds.items()},
                           "alternatives": round(self.polisher.seconds, 4)}}
