"""A query's time budget as one object, in the spirit of OMPL's PlannerTerminationCondition: the
run asks it whether time is left, whether a step of a given cost still fits, and for the
absolute time a slice must end by, instead of each step doing its own clock arithmetic."""
from __future__ import annotations

import time


class Deadline:
    """``budget`` seconds from construction. ``at`` is the end on ``time.monotonic()``'s clock
    (what the searches take as their deadline); ``elapsed`` is measured with ``perf_counter``,
    as the run's timings are."""

    def __init__(self, budget: float):
        self.budget = budget
        self._began = time.perf_counter()
        self.at = time.monotonic() + budget

    def elapsed(self) -> float:
        """Seconds since the budget began."""
        return time.perf_counter() - self._began

    def remaining(self) -> float:
        """Seconds left (negative once the deadline has passed)."""
        return self.at - time.monotonic()

    def passed(self) -> bool:
        """The deadline has come."""
        return time.monotonic() >= self.at

    def fits(self, seconds: float) -> bool:
        """A step of about ``seconds`` would end by the deadline."""
        return time.monotonic() + seconds <= self.at

    def within(self, seconds: float) -> float:
        """The end of a slice of ``seconds`` from now, never past the deadline."""
        return min(self.at, time.monotonic() + seconds)
