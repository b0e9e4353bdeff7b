"""What a query run may use of its planner, handed over explicitly (``RunContext``)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.termination import TerminationCondition
from fibration_ros.core.verify import ArmChecker
from fibration_ros.stages.chain import StageCache


@dataclass(frozen=True)
class RunContext:
    """The planner's state one query run works with, and nothing else of it. The planner holds
    its lock for the whole run, so none of this changes under the run. What is costly to get
    ready comes as a function, called only when the run first needs it: the stage cache (a
    deferred obstacle update is applied then), whether obstacles come near link 1, the search
    checker for the start's clearance."""

    scene: Scene
    resolution: Resolution
    max_refinements: int
    validity: ArmChecker                 # the reference checker (shapely decides inside)
    heuristics: dict                     # the search's distance fields per goal, kept across runs
    resolutions_built: set[Resolution]   # resolutions whose stages are cached; a run adds to it
    stage_cache: Callable[[], StageCache]
    near_link1: Callable[[], bool]
    search_checker: Callable[[float], ArmChecker]
    # (path, query, joint limits, max_joint_step, timings, stop) -> the verified PlanResult, or
    # None; Terminated when ``stop`` (core/termination) cuts the verification short
    trajectory: Callable[[Any, Query, Any, float, dict, TerminationCondition], PlanResult | None]
    link_checks: Callable[[], int]

    @property
    def stages(self) -> StageCache:
        return self.stage_cache()

    @property
    def obstacles_near_link1(self) -> bool:
        return self.near_link1()
