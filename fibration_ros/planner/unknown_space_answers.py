"""The answers of a plan among an occupancy grid, each saying which model of the unknown space it
holds for (``holds_for`` in ``stats["unknown_space"]``, and in the message):

- ``any``: whatever the unknown cells hold (a trajectory clear of every occupied and unknown cell,
  a certificate that holds with every unknown cell free, or one no obstacle enters);
- ``obstacle``: only if every unknown cell is an obstacle (a certificate of the obstacle model);
- ``free``: only if every unknown cell is free (a trajectory of the free model that crosses some);
- None: an ``unknown`` answer, which claims nothing.
"""
from __future__ import annotations

from fibration_ros.core.result import PlanResult, Reason, Status
from fibration_ros.core.occupancy_grid import UnknownSpace
from fibration_ros.core.scene import Arm, Query
from fibration_ros.planner import outcomes

# proofs no obstacle enters: they hold whatever any cell holds
OBSTACLE_FREE_PROOFS = (Reason.GOAL_BEYOND_REACH, Reason.GOAL_INSIDE_INNER_REACH, Reason.START_OUTSIDE_LIMITS,
                        Reason.GOAL_OUTSIDE_LIMITS)

HOLDS_FOR = {"any": "whatever the unknown cells hold", "obstacle": "with every unknown cell an obstacle",
             "free": "with every unknown cell free"}


def side_summary(model: UnknownSpace, result: PlanResult) -> dict:
    """One model's run, as the answer lists it."""
    times = result.stats.get("time_s", {})
    summary = {"unknown_cells": model.value, "status": result.status.value, "message": result.message,
               "work_clock_s": result.stats.get("work_clock_s"), "time_s": times.get("unknown_space_run"),
               "grid_obstacles_s": times.get("grid_obstacles"),
               "steps_s": {step: seconds for step, seconds in times.items() if step != "unknown_space_run"}}
    if result.reason is not None:
        summary["reason"] = result.reason.value
    if result.certificate is not None:
        summary["certificate"] = result.certificate.to_dict()
    return summary


def _annotated(result: PlanResult, requested: UnknownSpace, holds_for: str | None, sides: list, grid: dict,
               **more) -> PlanResult:
    result.stats["unknown_space"] = {"model": requested.value, "holds_for": holds_for, "sides": sides,
                                     "grid": grid, **more}
    return result


def feasible(result: PlanResult, requested: UnknownSpace, sides: list, grid: dict,
             crossed: dict | None = None) -> PlanResult:
    """A verified trajectory: clear of every unknown cell (``crossed`` None), so it holds for any
    model; or of the free model, crossing the unknown cells ``crossed`` names."""
    if crossed is None:
        result.message += " (clear of every occupied and unknown cell: safe whatever the unseen space holds)"
        return _annotated(result, requested, "any", sides, grid)
    result.message += (f" (only with every unknown cell free: it crosses {crossed['cells']} unknown cells"
                       + (" and the unseen plane beyond the grid" if crossed["leaves_grid"] else "") + ")")
    return _annotated(result, requested, "free", sides, grid, crossed=crossed)


def infeasible(result: PlanResult, arm: Arm, query: Query, model: UnknownSpace, requested: UnknownSpace,
               sides: list, grid: dict) -> PlanResult:
    """A certificate of ``model``'s run: it holds for any model when no obstacle enters its rule or
    the unknown cells were free in it (more obstacles never make a motion possible)."""
    certificate = result.certificate
    holds_for = ("any" if model is UnknownSpace.FREE or certificate.reason in OBSTACLE_FREE_PROOFS
                 else model.value)
    certificate.evidence["unknown_cells"] = "free" if model is UnknownSpace.FREE else model.value
    certificate.evidence["holds_for"] = holds_for
    phrase = {"any": "with every unknown cell free, so whatever the unseen space holds",
              "obstacle": "only with every unknown cell an obstacle"}[holds_for]
    if model is UnknownSpace.OBSTACLE and holds_for == "any":
        phrase = "whatever the unseen space holds: no obstacle enters the rule"
    certificate.explanation = f"{certificate.explanation} ({phrase})"
    answer = outcomes.infeasible(arm, certificate, query)
    answer.stats = result.stats
    return _annotated(answer, requested, holds_for, sides, grid)


def depends_on_unknown_space(arm: Arm, motion: PlanResult, crossed: dict, sides: list, grid: dict) -> PlanResult:
    """``unknown``: a verified motion exists among the occupied cells, and it crosses unknown cells
    (``crossed``), while none clear of them is known (with them all occupied, possibly none)."""
    obstacle_side = next(side for side in sides if side["unknown_cells"] == "obstacle")
    without = ("with them all occupied no motion exists" if obstacle_side["status"] == "infeasible"
               else "none clear of them was found")
    beyond = " and the unseen plane beyond the grid" if crossed["leaves_grid"] else ""
    bounds = crossed["bounds"]
    where = "" if bounds is None else f" in [{bounds[0]:.2f}, {bounds[2]:.2f}] x [{bounds[1]:.2f}, {bounds[3]:.2f}] m"
    tried = [{"unknown_cells": "obstacle", "outcome": obstacle_side["message"]},
             {"unknown_cells": "free", "outcome": "a verified motion that crosses unknown cells"}]
    result = PlanResult(Status.UNKNOWN, arm.joint_names, unknown_reason=Reason.DEPENDS_ON_UNKNOWN_SPACE,
                        tried=tried, stats=motion.stats,
                        message=f"unknown: depends on the unseen space: a verified motion avoids every occupied "
                                f"cell but crosses {crossed['cells']} unknown cells{where}{beyond}, and {without}")
    return _annotated(result, UnknownSpace.TWO_SIDED, None, sides, grid, crossed=crossed,
                      motion=motion.trajectory.to_dict())


def start_in_occupied_cells(arm: Arm, cells: dict, requested: UnknownSpace, grid: dict) -> PlanResult:
    """``unknown``: the start's links lie in the occupied ``cells`` (``grid_sweep.cells_report``).
    Most often a sensor that sees the arm marks the arm itself occupied, so no proof is made of
    them; the cells are named for the user to clear (a costmap's footprint clearing, a self
    filter) or to look at."""
    where = "" if cells["bounds"] is None else (f" in [{cells['bounds'][0]:.2f}, {cells['bounds'][2]:.2f}] x "
                                                f"[{cells['bounds'][1]:.2f}, {cells['bounds'][3]:.2f}] m")
    note = (f"the start's links lie in {cells['cells']} occupied cells of the grid{where}: a sensor that sees the "
            "arm marks its own links occupied; clear them from the map (a costmap's footprint clearing, a self "
            "filter) or move the arm")
    result = PlanResult(Status.UNKNOWN, arm.joint_names, unknown_reason=Reason.START_IN_OCCUPIED_CELLS,
                        tried=[{"outcome": note}], message=f"unknown: {note}")
    return _annotated(result, requested, None, [], grid, start_cells=cells)


def undecided(arm: Arm, results: list[tuple[UnknownSpace, PlanResult]], requested: UnknownSpace, sides: list,
              grid: dict) -> PlanResult:
    """``unknown``: no model's run decided (the reason is the last run's)."""
    last = results[-1][1]
    tried = [{"unknown_cells": model.value, **entry} for model, result in results for entry in result.tried]
    lines = "; ".join(f"{HOLDS_FOR[model.value]}: {result.message}" for model, result in results)
    reason = last.unknown_reason if last.status is Status.UNKNOWN else Reason.SEARCH_EXHAUSTED
    answer = PlanResult(Status.UNKNOWN, arm.joint_names, unknown_reason=reason, tried=tried, stats=last.stats,
                        message=f"unknown: {lines}")
    return _annotated(answer, requested, None, sides, grid)
