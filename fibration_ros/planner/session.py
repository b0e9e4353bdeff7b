"""A planning session: the planner and what a caller's later requests depend on, without ROS.

As MoveIt keeps its PlanningContext apart from move_group, and nav2 its planner plugins apart
from planner_server, the node only converts messages and publishes; a ``PlanningSession`` makes
every decision about plans. It owns the planner per arm, resolution and occupancy grid
(``session_planner``: only the obstacles or the grid's cells changed, the planner is updated,
not rebuilt; among a grid it is an ``UnknownSpacePlanner``), the last plan and the decided answer
(the very same request is answered again with it), the re-check of the last trajectory after an
obstacle or grid change (against what it was verified among: the other obstacles and, with a
grid, the cells' outer side, every unknown cell included unless the model is ``free``), and the
stage pictures' cells. It lives in the planning process (planning_process), and every method
takes the call's termination condition (``cancelled``: a newer request, a shutdown) and asks it
between its steps.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Status
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import TerminationCondition, Terminated, never
from fibration_ros.planner.plan_request import GridInput, PlanRequest
from fibration_ros.planner.recheck import LastPlan, Recheck, Verdict, remaining_path, verify_rest
from fibration_ros.planner.session_planner import SessionPlanner
from fibration_ros.planner.stage_cells import StageCells, stage_cells


@dataclass(frozen=True)
class PlanAnswer:
    """A session's answer to a plan: the planner's result, and whether it is the decided answer
    of the very same request given again (its trajectory then is the one answered before)."""

    result: PlanResult
    again: bool = False


@dataclass(frozen=True)
class RecheckRequest:
    """A re-check of the last trajectory among ``scene``'s obstacles, for an arm at ``start``
    (None: not known), whose current request (None: no goal yet) is ``request``; ``changes``:
    which inputs changed since the last re-check ("obstacles", "goal", "start", "settings"),
    ``auto_replan``: whether the caller replans on its own (only then is a trajectory kept);
    ``occupancy``: the grid beside the scene's obstacles (a change of its cells is an obstacle
    change)."""

    scene: Scene
    start: tuple[float, ...] | None
    request: PlanRequest | None
    changes: frozenset[str]
    auto_replan: bool
    occupancy: GridInput | None = None


class PlanningSession:
    """``plan``, ``replan``, ``recheck``, ``stage_cells`` and ``prepare``; one call at a time.
    ``last`` is what must outlive the session's process (the trajectory answered last): a new
    session starts from it (``PlanningSession(last)``)."""

    def __init__(self, last: LastPlan | None = None):
        self.last = last
        self.planners = SessionPlanner()
        self._decided: tuple[PlanRequest, PlanResult] | None = None
        # (rest, the obstacles it was verified among): the arm's rest of the last trajectory
        # that the latest re-check found blocked, repaired by the next replan
        self._blocked: tuple[np.ndarray, tuple] | None = None

    def prepare(self, scene: Scene, resolution: Resolution, cancelled: TerminationCondition = never,
                occupancy: GridInput | None = None) -> None:
        """The planner for a scene (and grid) built before its first plan (its checkers and the
        base stage's occupancy, which no start changes), so that the first plan costs what
        later ones do."""
        planner = self.planners.first_planner(scene, resolution, occupancy)
        planner.stages.base_occupancy(resolution.base_grid, {"stage_link_checks": 0})

    def plan(self, request: PlanRequest, cancelled: TerminationCondition = never) -> PlanAnswer:
        """The request's answer: the decided one again for the very same request (it was
        verified, or proved, for exactly these inputs, and the caller can reproduce it), else
        the planner's within the request's budget."""
        if self._decided is not None and self._decided[0] == request:
            return self._answered(request, self._decided[1], again=True)
        timings: dict = {}
        planner = self.planners.planner(request.scene, request.resolution, request.occupancy, timings)
        result = planner.plan(request.query, request.budget, max_joint_velocity=request.max_joint_velocity,
                              max_joint_acceleration=request.max_joint_acceleration, seed=request.seed,
                              terminate=cancelled, max_joint_jerk=request.max_joint_jerk)
        result.stats.setdefault("time_s", {}).update(timings)
        if result.status in (Status.FEASIBLE, Status.INFEASIBLE):
            self._decided = (request, result)
        return self._answered(request, result, cancelled=cancelled)

    def replan(self, request: PlanRequest, cancelled: TerminationCondition = never) -> PlanAnswer:
        """``plan`` for an arm on the last trajectory: when the latest re-check found its rest
        blocked, that rest is repaired first (FibrationPlanner.replan), else a plan."""
        blocked, self._blocked = self._blocked, None
        if blocked is None:
            return self.plan(request, cancelled)
        rest, planned_among = blocked
        timings: dict = {}
        # a repair needs no stage: they catch up if the plan falls back to them
        planner = self.planners.planner(request.scene, request.resolution, request.occupancy, timings,
                                        defer_stages=True)
        result = planner.replan(request.query, rest, request.budget, max_joint_velocity=request.max_joint_velocity,
                                max_joint_acceleration=request.max_joint_acceleration,
                                previous_obstacles=planned_among, seed=request.seed, terminate=cancelled,
                                max_joint_jerk=request.max_joint_jerk)
        result.stats.setdefault("time_s", {}).update(timings)
        return self._answered(request, result, cancelled=cancelled)

    def _answered(self, request: PlanRequest, result: PlanResult, again: bool = False,
                  cancelled: TerminationCondition = never) -> PlanAnswer:
        """The answer becomes the last plan, unless the call was cancelled meanwhile: then its
        caller takes no answer, and none is kept (Terminated). Its scene is what its trajectory
        was verified against."""
        if cancelled():
            raise Terminated("cancelled before its answer was given")
        trajectory = result.trajectory if result.status is Status.FEASIBLE else None
        verified_among = self.planners.trajectory_scene(request.scene, request.occupancy)
        self.last = LastPlan(verified_among, None if trajectory is None else trajectory.positions, request,
                             motion=None if trajectory is None else trajectory.motion())
        return PlanAnswer(result, again)

    def recheck(self, check: RecheckRequest, cancelled: TerminationCondition = never) -> Recheck:
        """Re-verify the last trajectory against new obstacles and cells (exactly, under
        continuous motion): the part left from where the arm is, or all of it when the arm is
        not on it. Kept (the last plan from now on, valid among these obstacles) when it is
        valid, the arm on it, only obstacles changed since it was planned, the caller replans on
        its own and aims as before; invalidated when it collides (its rest then is repaired by
        ``replan``)."""
        last, self._blocked = self.last, None
        if last is None or last.positions is None or len(last.positions[0]) != check.scene.arm.n:
            return Recheck(Verdict.NOTHING)
        scene = self.planners.trajectory_scene(check.scene, check.occupancy)
        # an obstacle change back to the set last checked still needs its answer (kept, not a
        # replan); the arm may have moved along since, so the rest is checked again
        if scene == last.scene and not (check.auto_replan and "obstacles" in check.changes):
            return Recheck(Verdict.NOTHING)
        rest = None if check.start is None else remaining_path(last.positions, check.start,
                                                               check.scene.arm.limited)
        verdict, joined = verify_rest(last, rest, scene)
        aims_as_before = check.request is not None and check.request.aims_as(last.request)
        if not verdict.ok:
            if rest is not None and aims_as_before:
                self._blocked = (rest, last.scene.obstacles)
            return Recheck(Verdict.INVALIDATED, failed_segment=verdict.failed_segment,
                           min_clearance=verdict.min_clearance, from_arm=rest is not None)
        if not (rest is not None and check.changes <= {"obstacles"} and check.auto_replan and aims_as_before):
            return Recheck(Verdict.VALID)
        self.last = dataclasses.replace(last, scene=scene, verified_from=joined)
        return Recheck(Verdict.KEPT, positions=last.positions, rejoined_at=tuple(map(float, rest[0])))

    def stage_cells(self, scene: Scene, resolution: Resolution, start, cancelled: TerminationCondition = never,
                    until: float = float("inf"), occupancy: GridInput | None = None) -> list[StageCells]:
        """The stage workspaces of the start's base component as the markers draw them (among a
        grid: of the model that plans first, ``SessionPlanner.first_planner``), built one lift
        at a time: between lifts it stops (Terminated) once ``cancelled`` says so or ``until``
        (time.monotonic()) has passed; the lifts built stay with the planner."""
        planner = self.planners.first_planner(scene, resolution, occupancy)
        for upto in range(1, scene.arm.n):
            if cancelled() or time.monotonic() >= until:
                raise Terminated(f"stopped after building R_1R..R_{upto - 1}R")
            if len(planner.stage_workspaces(start, upto=upto)) < upto:
                break   # the start cell is blocked: no stage at all
        if cancelled() or time.monotonic() >= until:
            raise Terminated("stopped before the last lift")
        return [stage_cells(w) for w in planner.stage_workspaces(start)]
