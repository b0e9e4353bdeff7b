"""Planning among an occupancy grid with unseen space: answers that hold whatever it holds.

The grid's unknown cells (and the plane beyond the grid, which no sensor saw) make two one-sided
models, each planned by its own ``FibrationPlanner`` beside the scene's other obstacles:
- ``obstacle``: every unknown cell is an obstacle. A trajectory clear of it is clear of every
  occupied and unknown cell: safe whatever the unseen space holds.
- ``free``: every unknown cell is free. A proof here holds with the unknown cells free, and so
  whatever they hold (obstacles only ever take motions away).
Each planner plans among the INNER cells (``core/grid_obstacles``), so its proofs hold among
the cells themselves, and each trajectory is verified again against the OUTER cells before it is
an answer, so it is clear of the cells themselves.

``two_sided`` (the default) runs both on one budget, in this order:
1. the free model, for up to two thirds of the budget: its certificate is the answer, and so is
   its trajectory when it is clear of every unknown cell too;
2. when that did not decide, the obstacle model, for the rest of the budget (the whole less the
   work the first run did, on its work clock): its trajectory is the answer;
3. otherwise, when the free model found a verified motion, ``unknown``,
   ``depends_on_unknown_space``, naming the unknown cells that motion crosses (what a user
   should look at) and whether the obstacle model proved that none exists without them;
   otherwise ``unknown`` with what both runs tried.
The free model goes first because it decides two classes alone, with one run: a proof among
fewer obstacles, and a motion that happens to avoid the unseen space; it ends early when it
finds a motion, so the obstacle model's search for one clear of the unknown cells keeps the rest
of the budget. Were the free model to use its whole share without an answer, the obstacle
model, whose problem is harder, could rarely answer in the rest.
``obstacle`` and ``free`` answer with that model alone.
"""
from __future__ import annotations

import threading
import time

import numpy as np

from fibration_ros.core.grid_obstacles import GridObstacles, Side
from fibration_ros.core.grid_sweep import cells_report, swept_cells
from fibration_ros.core.occupancy_grid import GridCells, UnknownSpace, unknown_space
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Reason, Status, Trajectory
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.kinematics import link_displacement_bounds
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, verify_trajectory
from fibration_ros.planner import unknown_space_answers as answers
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.fibration_planner import FibrationPlanner, prepare_search

# the free model's share of a two-sided budget (the obstacle model gets the rest)
FREE_MODEL_SHARE = 2 / 3


class UnknownSpacePlanner:
    """Plans among ``scene`` (the arm and its other obstacles) and the classified grid ``cells``
    under one model of the unknown space (``UnknownSpace``, default two-sided). ``plan`` takes
    ``FibrationPlanner.plan``'s arguments and answers as it does, each answer saying in
    ``stats["unknown_space"]`` which model it holds for (``unknown_space_answers``). The
    one-sided planners are built when first needed and kept (their stages serve later
    queries); ``update`` moves them to new cells or obstacles incrementally. One query at a time."""

    def __init__(self, scene: Scene, cells: GridCells, model=UnknownSpace.TWO_SIDED,
                 resolution: Resolution = Resolution(), **planner_options):
        self.scene = scene
        self.model = unknown_space(model)
        self.resolution, self.planner_options = resolution, planner_options
        self._planners: dict[UnknownSpace, FibrationPlanner] = {}
        self._lock = threading.Lock()
        self._set_cells(cells)

    def _set_cells(self, cells: GridCells) -> None:
        arm = self.scene.arm
        self.cells = cells
        self.grid_obstacles = GridObstacles(cells, arm.total_length + arm.link_radius)

    def model_scene(self, model: UnknownSpace, side: Side) -> Scene:
        """The scene of a one-sided model: the other obstacles and the model's cells on ``side``."""
        return Scene(self.scene.arm, self.scene.obstacles + self.grid_obstacles.obstacles(model, side))

    def planner(self, model: UnknownSpace) -> FibrationPlanner:
        """The one-sided model's planner (on the INNER cells)."""
        if model not in self._planners:
            self._planners[model] = FibrationPlanner(self.model_scene(model, Side.INNER), self.resolution,
                                                     **self.planner_options)
        return self._planners[model]

    def update(self, cells: GridCells | None = None, obstacles=None) -> None:
        """Plan among new grid cells and/or other obstacles from now on; the planners built keep
        their stages where the change does not reach (``FibrationPlanner.update_obstacles``)."""
        with self._lock:
            if obstacles is not None:
                self.scene = Scene(self.scene.arm, tuple(obstacles))
            if cells is not None:
                self._set_cells(cells)
            for model, planner in self._planners.items():
                planner.update_obstacles(self.model_scene(model, Side.INNER).obstacles)

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float = 2.0, wall_budget: float | None = None,
             **options) -> PlanResult:
        """``FibrationPlanner.plan`` under this planner's model of the unknown space, within
        ``time_budget`` in all (``wall_budget`` as there). ``options``: the rest of plan()'s
        arguments (velocity and acceleration limits, joint step, seed)."""
        if not time_budget > 0:
            return self.planner(UnknownSpace.FREE).plan(query, time_budget, **options)   # refused there
        wall = time_budget if wall_budget is None else min(time_budget, wall_budget)
        prepare_seconds = prepare_search()   # before the clock, as in FibrationPlanner.plan
        with self._lock:
            began = time.perf_counter()
            if self.model is UnknownSpace.TWO_SIDED:
                result = self._two_sided(query, time_budget, wall, options)
            else:
                result = self._one_sided(self.model, query, self._side(self.model, query, time_budget, wall, options))
            times = result.stats.setdefault("time_s", {})
            times["total"] = time.perf_counter() - began   # every model's run and check
            times["grid_obstacles"] = sum(side["grid_obstacles_s"] or 0.0
                                          for side in result.stats["unknown_space"]["sides"])
            if prepare_seconds:
                times["prepare"] = prepare_seconds
            return result

    def _side(self, model: UnknownSpace, query: Query, budget: float, wall: float, options) -> PlanResult:
        """One model's run; its trajectory verified against the model's OUTER cells (``unknown``
        when it touches them, which the search's safety margin leaves for rounding only)."""
        began = time.perf_counter()
        planner = self.planner(model)
        built = time.perf_counter() - began
        # the schedule is this side's share of the budget; the wall what is left of the call's
        result = planner.plan(query, Budget(budget, time.monotonic() + max(1e-3, wall - built)), **options)
        result.stats["time_s"]["grid_obstacles"] = built
        if result.status is Status.FEASIBLE:
            # the checks against the cells take the trajectory as straight motions between its
            # points: the motion that stops at every corner of the verified path is exactly that
            # (a blend, certified against the model's cells only, could reach into unknown ones)
            trajectory = result.trajectory = Trajectory.timed(
                result.joint_names, result.trajectory.path, options.get("max_joint_velocity", 1.0),
                options.get("max_joint_acceleration"), options.get("max_joint_jerk"))
            clearance = result.message[result.message.index(", min clearance"):]
            result.message = (f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                              f"{trajectory.time_from_start[-1]:.2f} s{clearance}")
            check = verify_trajectory(self.model_scene(model, Side.OUTER), result.trajectory.positions)
            if not check.ok:
                note = f"its trajectory meets the cells' outer bound: {check.detail}"
                result = PlanResult(Status.UNKNOWN, result.joint_names, unknown_reason=Reason.SEARCH_EXHAUSTED,
                                    tried=[*result.tried, {"outcome": note}], stats=result.stats,
                                    message=f"unknown: {note}")
        result.stats["time_s"]["unknown_space_run"] = time.perf_counter() - began
        return result

    def _crossed(self, result: PlanResult) -> dict | None:
        """None when the trajectory is clear of every unknown cell and the plane beyond the grid
        (the reference verification against the obstacle model's OUTER cells), else the unknown
        cells it may cross (``grid_sweep``)."""
        began = time.perf_counter()
        positions, arm = result.trajectory.positions, self.scene.arm
        every_cell = self.model_scene(UnknownSpace.OBSTACLE, Side.OUTER)
        crossed = None
        if not verify_trajectory(every_cell, positions).ok:
            # the motions whose ends' clearances cover the links' displacement meet no cell
            clearances = ArmChecker(every_cell, exact_within=VERIFY_EXACT_WITHIN).link_clearances(positions)
            moved = link_displacement_bounds(arm.link_lengths, np.diff(positions, axis=0))
            uncertain = ~(clearances[:-1] + clearances[1:] > moved).all(axis=1)
            grid_obstacles = self.grid_obstacles
            met, leaves = swept_cells(grid_obstacles.grid, grid_obstacles.unknown, arm, positions, uncertain)
            crossed = {**cells_report(grid_obstacles.grid, met), "leaves_grid": leaves}
        result.stats["time_s"]["unknown_cells_check"] = time.perf_counter() - began
        return crossed

    def _one_sided(self, model: UnknownSpace, query: Query, result: PlanResult) -> PlanResult:
        sides, grid = [answers.side_summary(model, result)], self.grid_obstacles.summary()
        if result.status is Status.INFEASIBLE:
            return answers.infeasible(result, self.scene.arm, query, model, self.model, sides, grid)
        if result.status is Status.FEASIBLE:
            crossed = None if model is UnknownSpace.OBSTACLE else self._crossed(result)
            return answers.feasible(result, self.model, sides, grid, crossed)
        return answers.undecided(self.scene.arm, [(model, result)], self.model, sides, grid)

    def _two_sided(self, query: Query, budget: float, wall: float, options) -> PlanResult:
        arm, grid = self.scene.arm, self.grid_obstacles.summary()
        free = self._side(UnknownSpace.FREE, query, FREE_MODEL_SHARE * budget, FREE_MODEL_SHARE * wall, options)
        sides = [answers.side_summary(UnknownSpace.FREE, free)]
        if free.status is Status.INFEASIBLE:
            return answers.infeasible(free, arm, query, UnknownSpace.FREE, self.model, sides, grid)
        crossed = self._crossed(free) if free.status is Status.FEASIBLE else None
        if free.status is Status.FEASIBLE and crossed is None:
            return answers.feasible(free, self.model, sides, grid)
        spent_work = free.stats.get("work_clock_s", FREE_MODEL_SHARE * budget)
        spent_wall = free.stats["time_s"]["unknown_space_run"] + free.stats["time_s"].get("unknown_cells_check", 0.0)
        obstacle = self._side(UnknownSpace.OBSTACLE, query, max(1e-3, budget - spent_work),
                              max(1e-3, wall - spent_wall), options)
        sides.append(answers.side_summary(UnknownSpace.OBSTACLE, obstacle))
        if obstacle.status is Status.FEASIBLE:
            return answers.feasible(obstacle, self.model, sides, grid)
        if free.status is Status.FEASIBLE:
            return answers.depends_on_unknown_space(arm, free, crossed, sides, grid)
        return answers.undecided(arm, [(UnknownSpace.FREE, free), (UnknownSpace.OBSTACLE, obstacle)], self.model,
                                 sides, grid)
