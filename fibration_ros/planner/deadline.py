"""A query's time budget as one object, in the spirit of OMPL's PlannerTerminationCondition: the
run asks it whether time is left, whether a step of a given cost still fits, and for the end a
slice must stop at, instead of each step doing its own clock arithmetic.

Its time is a ``WorkClock``'s (core/work_clock): nominal seconds counted from the work done, so
the same query and seed get the same schedule, and the same answer, on any machine. The budget
also holds in wall time: the clock's wall limit is the budget, and a run is over at whichever
comes first; a run the wall ends first (a loaded or slow machine) may end otherwise.
"""
from __future__ import annotations

import time

from fibration_ros.core.work_clock import WorkClock


class Deadline:
    """``budget`` seconds from construction, on ``clock`` (which starts at 0, so ``at`` is the
    budget) and on the wall (``wall_budget`` seconds when given). ``elapsed`` is the wall time
    spent (the run's reported timings); ``spent`` the work clock's."""

    def __init__(self, budget: float, wall_budget: float | None = None):
        self.budget = budget
        self._began = time.perf_counter()
        self.clock = WorkClock(budget if wall_budget is None else wall_budget)
        self.at = budget

    def elapsed(self) -> float:
        """Wall seconds since the budget began."""
        return time.perf_counter() - self._began

    def spent(self) -> float:
        """Nominal seconds of work since the budget began."""
        return self.clock.now()

    def remaining(self) -> float:
        """Nominal seconds left (negative once the deadline has passed)."""
        return self.at - self.clock.now()

    def passed(self) -> bool:
        """The deadline has come, on the work clock or on the wall."""
        return not self.clock.before(self.at)

    def fits(self, seconds: float, wall_seconds: float | None = None) -> bool:
        """A step of about ``seconds`` (nominal) would end by the deadline, on both clocks;
        ``wall_seconds``: what it is expected to take on the wall, when that is known apart
        (a stage's measured cost: nominal costs do not see how obstacles weigh on it)."""
        wall = seconds if wall_seconds is None else max(seconds, wall_seconds)
        return self.clock.now() + seconds <= self.at and self.clock.wall_fits(wall)

    def within(self, seconds: float) -> float:
        """The end of a slice of ``seconds`` from now, never past the deadline."""
        return min(self.at, self.clock.now() + seconds)

    def terminated(self) -> bool:
        """The termination condition of the run's long steps (core/termination): the base
        stage and the lifts ask it between their chunks of work and stop once the wall limit
        has come. Only the wall can end a step midway (its nominal cost is charged when it is
        done), so a step it cuts short is the one place where the clock of the wall, not the
        work, shapes the answer."""
        return self.clock.out_of_time()

    def termination_after(self, grace: float):
        """A termination condition that stops ``grace`` wall seconds after the limit: for the
        check of an answer already found, which the deadline would otherwise throw away."""
        limit = self.clock.wall_at + grace

        def terminated() -> bool:
            over = time.monotonic() >= limit
            self.clock.cut_by_wall |= over
            return over
        return terminated

    def charge(self, seconds: float) -> None:
        """Count ``seconds`` of nominal work done outside the clock's metered calls (a stage)."""
        self.clock.charge(seconds)
