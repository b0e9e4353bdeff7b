"""When long work must stop: the termination condition, in the spirit of OMPL's
PlannerTerminationCondition.

A termination condition is a callable that takes no argument and returns True once the work
must stop: its deadline has passed, a newer request cancelled it, or the process is shutting
down. Work whose cost grows with the input (the base stage, a lift, an obstacle union, the final
verification) takes one and asks it between its steps; when it says stop, the work raises
``Terminated`` and leaves nothing half-built behind (a cache keeps only what was finished).
"""
from __future__ import annotations

from typing import Callable

TerminationCondition = Callable[[], bool]


class Terminated(Exception):
    """The work stopped because its termination condition said so; the message says how far
    it came."""


def never() -> bool:
    """The condition of work that runs to its end."""
    return False
