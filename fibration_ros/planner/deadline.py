"""A query's time: the ``Budget`` it is given, in the one form it keeps from the node's
planning_timeout down to the core, and the ``Deadline`` a run asks, in the spirit of OMPL's
PlannerTerminationCondition: whether time is left, whether a step of a given cost still fits,
and for the end a slice must stop at, instead of each step doing its own clock arithmetic.

A Deadline's time is a ``WorkClock``'s (core/work_clock): nominal seconds counted from the work
done, so the same query and seed get the same schedule, and the same answer, on any machine.
The budget also holds in wall time, and the run's termination condition (a newer request, a
shutdown: core/termination) ends it too: a run is over at whichever comes first, and only a run
the wall clock (a loaded or slow machine) or its termination condition cuts short may differ.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.core.work_clock import WorkClock


@dataclass(frozen=True)
class Budget:
    """``seconds``: what the run's schedule is laid out for (nominal seconds of the work clock:
    the same inputs take the same steps whatever else a caller waited for); ``wall_deadline``:
    the ``time.monotonic()`` by which it must end (one clock for every process of the machine)."""

    seconds: float
    wall_deadline: float

    @classmethod
    def starting_now(cls, seconds: float) -> "Budget":
        return cls(seconds, time.monotonic() + seconds)

    def wall_left(self) -> float:
        """Wall seconds until the deadline (negative once it has passed)."""
        return self.wall_deadline - time.monotonic()

    def postponed(self, seconds: float) -> "Budget":
        """The same budget with its wall deadline ``seconds`` later (time not charged to it:
        the planning process preparing its kernels)."""
        return Budget(self.seconds, self.wall_deadline + seconds)

    def less(self, seconds: float) -> "Budget":
        """What is left to schedule after ``seconds`` of it went to a step of its own (a
        repair): the wall deadline stays."""
        return Budget(self.seconds - seconds, self.wall_deadline)


class Deadline:
    """A run's ``budget``, on ``clock`` (which starts at 0, so ``at`` is the budget's seconds)
    and on the wall (its wall deadline), ended early by ``terminate``. ``elapsed`` is the wall
    time spent (the run's reported timings); ``spent`` the work clock's."""

    def __init__(self, budget: Budget, terminate: TerminationCondition = never):
        self.budget = budget.seconds
        self._began = time.perf_counter()
        self.clock = WorkClock(budget.wall_left(), terminate)
        self.at = budget.seconds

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
        """The deadline has come, on the work clock or on the wall, or the run was stopped: the
        run's termination condition, as the stages and the verification ask it."""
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
        has come or the run is stopped. Only the wall can end a step midway (its nominal cost is
        charged when it is done), so a step it cuts short is the one place where the clock of
        the wall, not the work, shapes the answer."""
        return self.clock.out_of_time()

    def termination_after(self, grace: float) -> TerminationCondition:
        """A termination condition that stops ``grace`` wall seconds after the limit (or when
        the run is stopped): for the check of an answer already found, which the deadline would
        otherwise throw away."""
        limit = self.clock.wall_at + grace

        def terminated() -> bool:
            over = time.monotonic() >= limit
            self.clock.cut_by_wall |= over
            return over or self.clock.terminate()
        return terminated

    def charge(self, seconds: float) -> None:
        """Count ``seconds`` of nominal work done outside the clock's metered calls (a stage)."""
        self.clock.charge(seconds)
