"""The repair of a blocked trajectory before a new plan (``repair_attempt``), on what a run may
use of its planner (``RunContext``)."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.result import PlanResult
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.termination import TerminationCondition
from fibration_ros.core.verify import ArmChecker
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.search_checkers import SEARCH_EXACT_WITHIN
from fibration_ros.search import path_repair


def repair_attempt(context: RunContext, query: Query, previous_positions, previous_obstacles, timing,
                   max_joint_step: float, seconds: float, wall_seconds: float, seed: int,
                   terminate: TerminationCondition, blocking=None) -> tuple[PlanResult | None, dict]:
    """The verified answer through the repaired ``previous_positions`` (planned among
    ``previous_obstacles``, None: unknown) within ``seconds`` of the work clock and
    ``wall_seconds`` of the wall, or None; and what was done. A start in collision is not
    repaired. ``blocking``: the obstacles the path is split at (default: those not among
    ``previous_obstacles``)."""
    start = np.asarray(query.start, dtype=float)
    start_clearance = float(context.validity.link_clearances(start).min())
    if start_clearance <= 0:
        return None, {"outcome": "not tried"}
    # the split only steers the repair (its answer is verified in full), so it looks at the
    # obstacles the previous path was not planned among alone
    if blocking is None:
        planned_among = set(previous_obstacles or ())
        blocking = tuple(o for o in context.scene.obstacles if o not in planned_among)
    split_checker = ArmChecker(Scene(context.scene.arm, tuple(blocking)), exact_within=SEARCH_EXACT_WITHIN)
    return path_repair.repair(
        query, previous_positions, split_checker, context.search_checker(start_clearance), context.heuristics,
        lambda path, timings: context.trajectory(path, query, timing, max_joint_step, timings),
        max_joint_step, seconds, seed, wall_seconds=wall_seconds, terminate=terminate)
