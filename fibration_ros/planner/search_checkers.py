"""The search's collision checkers for one obstacle set, one per safety margin."""
from __future__ import annotations

import math

from fibration_ros.core.scene import Scene
from fibration_ros.core.verify import ArmChecker

# the search certifies motions with clearance lower bounds beyond this distance (m)
SEARCH_EXACT_WITHIN = 0.3


class SearchCheckers:
    """Searched motions keep ``safety_margin`` (m) from the obstacles where the start allows it;
    a start closer than that still gets a plan: the margin shrinks to fit it, in 0.1 mm steps,
    so the checkers stay few however many queries come."""

    def __init__(self, scene: Scene, safety_margin: float):
        self.scene, self.safety_margin = scene, safety_margin
        self._checkers: dict[float, ArmChecker] = {}

    def for_start(self, start_clearance: float) -> ArmChecker:
        # imported here: numba's import then falls on the processes that search, not on the
        # node, which imports the planner
        from fibration_ros.search.search_checker import search_checker
        if not math.isfinite(start_clearance):   # no obstacle at all
            return self._checkers.setdefault(self.safety_margin, search_checker(self.scene, self.safety_margin))
        margin = min(self.safety_margin, math.floor(0.5 * start_clearance / 1e-4) * 1e-4)
        if margin not in self._checkers:
            self._checkers[margin] = search_checker(self.scene, margin, exact_within=SEARCH_EXACT_WITHIN)
        return self._checkers[margin]

    @property
    def link_checks(self) -> int:
        return sum(c.link_checks for c in self._checkers.values())
