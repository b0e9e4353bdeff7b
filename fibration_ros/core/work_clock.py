"""A plan's schedule clock: nominal seconds counted from the work done, not read off the wall.

The planner splits its budget between stage lifts and search slices, and a slice's length
decides which path the search finds. Read off the wall, the split varies with the machine and
its load, so the same query and seed gave another trajectory on every call. ``WorkClock``
counts instead: every collision-checker call of the search (``MeteredChecker``), every
nearest-node query and goal draw, and every stage a run uses (``chain.stage_seconds``) adds
its nominal cost, about its wall time on the reference machine (a 2-core x86 with the
compiled kernels). The same scene, query, seed and checker kind then step through the same
schedule and end in the same trajectory on any machine, as long as the wall clock does not
end the run first.

The budget still holds in wall time: ``wall_at`` stops every loop when the wall clock runs
out, whatever the count says (``cut_by_wall`` records that it did), and so does the run's
termination condition (core/termination: cancelled by a newer request, or the process shutting
down). Only then can the schedule differ between runs (a loaded machine, a slower one, steps
that cost more than their count), and such a run answers ``unknown`` or with whatever it had
found: never a claim that the count decided.
"""
from __future__ import annotations

import math
import time

from fibration_ros.core.termination import TerminationCondition, never

# nominal costs (s), fitted to wall times on the reference machine (docs/performance.md: the
# work clock): a checker call's fixed cost (the kernel call and the numpy work around it, which
# is most of a tree round's), each link placed, each obstacle (circle, bounding circle, polygon
# edge) measured against a link (the checker's ``obstacle_tests``), each (node, joint,
# sample) a nearest-node query compares, a goal draw's fixed cost, each of its Newton
# iterations and each (seed, joint) they step, each A* expansion, each cell of the A*'s
# heuristic lattice (its obstacle test, graph and Dijkstra: about 1 us a cell)
CALL_SECONDS = 6e-5
LINK_CHECK_SECONDS = 1.5e-7
OBSTACLE_TEST_SECONDS = 1.5e-8
NEAREST_SECONDS = 3e-8
DRAW_SECONDS = 5e-4
NEWTON_ITERATION_SECONDS = 5e-5
NEWTON_SECONDS = 1.5e-7
EXPANSION_SECONDS = 1.5e-5
HEURISTIC_CELL_SECONDS = 1e-6


class WorkClock:
    """Nominal seconds of work since construction (``now``), and a wall-clock limit
    ``wall_seconds`` from construction that ends the run whatever the count says, as does
    ``terminate`` once it says stop."""

    def __init__(self, wall_seconds: float = math.inf, terminate: TerminationCondition = never):
        self.work = 0.0
        self.wall_at = time.monotonic() + wall_seconds
        self.terminate = terminate
        # the wall, not the count, stopped or skipped some step: the schedule may then differ
        # from another run's
        self.cut_by_wall = False

    def now(self) -> float:
        return self.work

    def charge(self, seconds: float) -> None:
        self.work += seconds

    def out_of_time(self) -> bool:
        """The wall-clock limit has come, or the termination condition says stop."""
        over = time.monotonic() >= self.wall_at
        self.cut_by_wall |= over
        return over or self.terminate()

    def before(self, deadline: float) -> bool:
        """Work may go on towards ``deadline`` (on this clock): it has not come, nor the wall
        limit, nor a stop."""
        return self.work < deadline and not self.out_of_time()

    def wall_fits(self, seconds: float) -> bool:
        """About ``seconds`` of work (nominal ~ wall) would end before the wall limit (and the
        run has not been stopped); asked once the count says it fits, a no here is the wall's."""
        fits = time.monotonic() + seconds <= self.wall_at
        self.cut_by_wall |= not fits
        return fits and not self.terminate()


class MeteredChecker:
    """An ``ArmChecker`` whose clearance and motion calls are charged to a clock: a call's fixed
    cost and its link checks (the checker's own count, the same on every run of a query). Every
    other attribute is the checker's."""

    def __init__(self, checker, clock: WorkClock):
        self._checker = checker
        self.clock = clock

    def __getattr__(self, name):
        return getattr(self._checker, name)

    def _counts(self) -> tuple[int, int]:
        return self._checker.link_checks, self._checker.obstacle_tests

    def _charge(self, before: tuple[int, int]) -> None:
        checks, tests = self._counts()
        self.clock.charge(CALL_SECONDS + LINK_CHECK_SECONDS * (checks - before[0])
                          + OBSTACLE_TEST_SECONDS * (tests - before[1]))

    def link_clearances(self, q):
        before = self._counts()
        clearances = self._checker.link_clearances(q)
        self._charge(before)
        return clearances

    def certify_motions(self, qa, qb, clear_a=None, clear_b=None):
        before = self._counts()
        ok = self._checker.certify_motions(qa, qb, clear_a, clear_b)
        self._charge(before)
        return ok
