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
1. the obstacle model, for half the budget: its trajectory is the answer, and so is a certificate
   of a rule no obstacle enters (reach, joint limits);
2. the free model, for the rest of the budget (the whole less the work the first run did): its
   certificate is the answer; its trajectory is the answer if it is clear of the unknown cells
   too; otherwise the answer is ``unknown``, ``depends_on_unknown_space``, naming the unknown
   cells that verified motion crosses (what a user should look at);
3. otherwise ``unknown`` with what both runs tried.
The obstacle model goes first because its answer is the one a robot can act on, and a motion
clear of the unseen space is the common case in a mapped workcell; its proof is only worth
having beside a motion of the free model, which its half of the budget leaves room for.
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
from fibration_ros.core.result import PlanResult, Reason, Status
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.kinematics import link_displacement_bounds
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, verify_trajectory
from fibration_ros.planner import unknown_space_answers as answers
from fibration_ros.planner.fibration_planner import FibrationPlanner, prepare_search

# the obstacle model's share of a two-sided budget
OBSTACLE_MODEL_SHARE = 0.5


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
        result = planner.plan(query, budget, wall_budget=max(1e-3, wall - built), **options)
        result.stats["time_s"]["grid_obstacles"] = built
        if result.status is Status.FEASIBLE:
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
        first = self._side(UnknownSpace.OBSTACLE, query, OBSTACLE_MODEL_SHARE * budget,
                           OBSTACLE_MODEL_SHARE * wall, options)
        sides = [answers.side_summary(UnknownSpace.OBSTACLE, first)]
        if first.status is Status.FEASIBLE:
            return answers.feasible(first, self.model, sides, grid)
        if first.status is Status.INFEASIBLE and first.certificate.reason in answers.OBSTACLE_FREE_PROOFS:
            return answers.infeasible(first, arm, query, UnknownSpace.OBSTACLE, self.model, sides, grid)
        spent_work = first.stats.get("work_clock_s", OBSTACLE_MODEL_SHARE * budget)
        spent_wall = first.stats["time_s"]["unknown_space_run"]
        second = self._side(UnknownSpace.FREE, query, max(1e-3, budget - spent_work), max(1e-3, wall - spent_wall),
                            options)
        sides.append(answers.side_summary(UnknownSpace.FREE, second))
        if second.status is Status.INFEASIBLE:
            return answers.infeasible(second, arm, query, UnknownSpace.FREE, self.model, sides, grid)
        if second.status is Status.FEASIBLE:
            crossed = self._crossed(second)
            if crossed is None:
                return answers.feasible(second, self.model, sides, grid)
            return answers.depends_on_unknown_space(arm, second, crossed, sides, grid)
        return answers.undecided(arm, [(UnknownSpace.OBSTACLE, first), (UnknownSpace.FREE, second)], self.model,
                                 sides, grid)
