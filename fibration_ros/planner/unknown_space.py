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
``obstacle`` and ``free`` answer with that model alone. The runs and the checks of their
trajectories are ``unknown_space_runs``.

A start whose links lie in occupied cells is answered ``unknown``, naming the cells, before any
run: a sensor that sees the arm marks the arm's own links occupied, and no proof rests on them.
"""
from __future__ import annotations

import threading
import time

import numpy as np

from fibration_ros.core.grid_obstacles import Side
from fibration_ros.core.grid_sweep import cells_report, swept_cells
from fibration_ros.core.grid_tiles import GridObstacles
from fibration_ros.core.occupancy_grid import GridCells, UnknownSpace, unknown_space
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Status
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker
from fibration_ros.planner import unknown_space_answers as answers
from fibration_ros.planner import unknown_space_runs as runs
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.fibration_planner import FibrationPlanner, prepare_search


def trajectory_model(model: UnknownSpace) -> UnknownSpace:
    """The one-sided model whose OUTER cells a trajectory answered under ``model`` is clear of:
    every occupied and unknown cell (two_sided and obstacle), the occupied cells (free)."""
    return UnknownSpace.FREE if model is UnknownSpace.FREE else UnknownSpace.OBSTACLE


def trajectory_scene(scene: Scene, grid_obstacles: GridObstacles, model: UnknownSpace) -> Scene:
    """What a trajectory answered under ``model`` among ``scene`` and the grid is verified
    against, and must stay clear of to be kept: the other obstacles and the cells' outer side."""
    return Scene(scene.arm, scene.obstacles + grid_obstacles.obstacles(trajectory_model(model), Side.OUTER))


class UnknownSpacePlanner:
    """Plans among ``scene`` (the arm and its other obstacles) and the classified grid ``cells``
    (or their ``grid_obstacles``, built already) under one model of the unknown space
    (``UnknownSpace``, default two-sided). ``plan`` and ``replan`` take
    ``FibrationPlanner.plan``'s and ``replan``'s arguments and answer as they do, each answer
    saying in ``stats["unknown_space"]`` which model it holds for (``unknown_space_answers``).
    The one-sided planners are built when first needed and kept (their stages serve later
    queries); ``update`` moves them to new cells or obstacles, which they take up incrementally
    when next asked. One query at a time."""

    def __init__(self, scene: Scene, cells: GridCells, model=UnknownSpace.TWO_SIDED,
                 resolution: Resolution = Resolution(), grid_obstacles: GridObstacles | None = None,
                 **planner_options):
        self.scene = scene
        self.model = unknown_space(model)
        self.resolution, self.planner_options = resolution, planner_options
        self._planners: dict[UnknownSpace, FibrationPlanner] = {}
        self._lock = threading.Lock()
        arm = scene.arm
        self.grid_obstacles = grid_obstacles or GridObstacles(cells, arm.total_length + arm.link_radius)

    @property
    def cells(self) -> GridCells:
        return self.grid_obstacles.cells

    def model_scene(self, model: UnknownSpace, side: Side) -> Scene:
        """The scene of a one-sided model: the other obstacles and the model's cells on ``side``."""
        return Scene(self.scene.arm, self.scene.obstacles + self.grid_obstacles.obstacles(model, side))

    def trajectory_scene(self) -> Scene:
        return trajectory_scene(self.scene, self.grid_obstacles, self.model)

    def planner(self, model: UnknownSpace) -> FibrationPlanner:
        """The one-sided model's planner, on the INNER cells of the current grid (an update is
        taken up here; its stages catch up when a query needs them)."""
        obstacles = self.model_scene(model, Side.INNER).obstacles
        planner = self._planners.get(model)
        if planner is None:
            planner = self._planners[model] = FibrationPlanner(Scene(self.scene.arm, obstacles), self.resolution,
                                                               **self.planner_options)
        elif planner.scene.obstacles != obstacles:
            planner.update_obstacles(obstacles, defer_stages=True)
        return planner

    def update(self, cells: GridCells | None = None, obstacles=None, model=None,
               grid_obstacles: GridObstacles | None = None) -> None:
        """Plan among new grid cells (or their ``grid_obstacles``), other obstacles and/or
        ``model`` from now on; the planners built keep their stages where the change does not
        reach (``FibrationPlanner.update_obstacles``), the unchanged tiles their polygons."""
        with self._lock:
            if obstacles is not None:
                self.scene = Scene(self.scene.arm, tuple(obstacles))
            if grid_obstacles is None and cells is not None:
                arm = self.scene.arm
                grid_obstacles = GridObstacles(cells, arm.total_length + arm.link_radius, previous=self.grid_obstacles)
            if grid_obstacles is not None:
                self.grid_obstacles = grid_obstacles
            if model is not None:
                self.model = unknown_space(model)

    def first_planner(self) -> FibrationPlanner:
        """The planner that runs first: the free model's, unless the model is obstacle."""
        return self.planner(UnknownSpace.OBSTACLE if self.model is UnknownSpace.OBSTACLE else UnknownSpace.FREE)

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float | Budget = 2.0, wall_budget: float | None = None,
             **options) -> PlanResult:
        """``FibrationPlanner.plan`` under this planner's model of the unknown space, within
        ``time_budget`` in all (seconds, or a ``Budget``; ``wall_budget`` as there). ``options``:
        the rest of plan()'s arguments (velocity, acceleration and jerk limits, joint step,
        seed, terminate)."""
        budget, wall = _seconds(time_budget, wall_budget)
        if not budget > 0:
            return self.planner(UnknownSpace.FREE).plan(query, budget, **options)   # refused there
        prepare_seconds = prepare_search()   # before the clock, as in FibrationPlanner.plan
        with self._lock:
            began = time.perf_counter()
            result = self._start_refusal(query)
            checked = time.perf_counter() - began   # builds the occupied cells' inner side, which the free model uses
            if result is None and self.model is UnknownSpace.TWO_SIDED:
                result = runs.two_sided(self, query, budget, wall, options)
            elif result is None:
                result = runs.one_sided(self, self.model, query, self.run(self.model, query, budget, wall, options),
                                        options)
            result.stats.setdefault("time_s", {})["start_cells_check"] = checked
            return _timed(result, began, prepare_seconds)

    def replan(self, query: Query, previous_positions, time_budget: float | Budget = 2.0,
               previous_obstacles=None, **options) -> PlanResult:
        """``plan`` for an arm on ``previous_positions``, verified among ``previous_obstacles``
        (the trajectory scene it was answered for): first the repair of the path in the model
        whose trajectories are answered (``FibrationPlanner.repair``, split where the obstacles
        of ``trajectory_scene`` not among those block it), its answer checked as a plan's; then
        ``plan`` with the rest of the budget."""
        budget = time_budget if isinstance(time_budget, Budget) else Budget.starting_now(time_budget)
        done = {"outcome": "not tried"}
        with self._lock:
            began = time.perf_counter()
            if self._start_refusal(query) is None:
                result, done, budget = self._repaired(query, previous_positions, budget, previous_obstacles, options)
                if result is not None:
                    return _timed(result, began, 0.0)
        result = self.plan(query, budget, **options)
        result.stats["repair"] = done
        return result

    def _repaired(self, query: Query, previous_positions, budget: Budget, previous_obstacles,
                  options) -> tuple[PlanResult | None, dict, Budget]:
        """The repair's feasible answer (or None), what it did, and the budget left for a plan."""
        began = time.perf_counter()
        model = trajectory_model(self.model)
        known = set(previous_obstacles or ())
        blocking = tuple(o for o in self.trajectory_scene().obstacles if o not in known)
        result, done, rest = self.planner(model).repair(query, previous_positions, budget, blocking=blocking,
                                                        **_repair_options(options))
        if result is None:
            return None, done, rest
        result.stats.setdefault("time_s", {})["unknown_space_run"] = time.perf_counter() - began
        result = runs.one_sided(self, model, query, result, options)
        result.stats["repair"] = done
        return (result if result.status is Status.FEASIBLE else None), done, rest

    def run(self, model: UnknownSpace, query: Query, budget: float, wall: float, options) -> PlanResult:
        """One model's run within ``budget`` of the work clock and ``wall`` seconds."""
        began = time.perf_counter()
        planner = self.planner(model)
        built = time.perf_counter() - began
        result = planner.plan(query, Budget(budget, time.monotonic() + max(1e-3, wall - built)), **options)
        result.stats["time_s"]["grid_obstacles"] = built
        result.stats["time_s"]["unknown_space_run"] = time.perf_counter() - began
        return result

    def _start_refusal(self, query: Query) -> PlanResult | None:
        """``unknown`` when the start's links lie in occupied cells (they meet the cells' inner
        side, so the cells themselves), naming the cells they may meet; None otherwise."""
        occupied = Scene(self.scene.arm, self.grid_obstacles.obstacles(UnknownSpace.FREE, Side.INNER))
        start = np.asarray(query.start, dtype=float)
        if not occupied.obstacles or len(start) != self.scene.arm.n:
            return None
        if (ArmChecker(occupied, exact_within=VERIFY_EXACT_WITHIN).link_clearances(start) > 0).all():
            return None
        grid = self.grid_obstacles.grid
        met, _ = swept_cells(grid, self.grid_obstacles.occupied, self.scene.arm, start[None])
        return answers.start_in_occupied_cells(self.scene.arm, cells_report(grid, met), self.model,
                                               self.grid_obstacles.summary())


def _seconds(time_budget: float | Budget, wall_budget: float | None) -> tuple[float, float]:
    """(the schedule's seconds, the wall's) of a budget given as seconds or as a Budget."""
    if isinstance(time_budget, Budget):
        wall = time_budget.wall_left()
        seconds = time_budget.seconds
    else:
        seconds = wall = time_budget
    return seconds, (wall if wall_budget is None else min(wall, wall_budget))


def _repair_options(options: dict) -> dict:
    return {key: options[key] for key in ("max_joint_velocity", "max_joint_step", "max_joint_acceleration", "seed",
                                          "terminate", "max_joint_jerk", "repair_seconds") if key in options}


def _timed(result: PlanResult, began: float, prepare_seconds: float) -> PlanResult:
    times = result.stats.setdefault("time_s", {})
    times["total"] = time.perf_counter() - began   # every model's run and check
    sides = result.stats.get("unknown_space", {}).get("sides", [])
    times["grid_obstacles"] = sum(side["grid_obstacles_s"] or 0.0 for side in sides)
    if prepare_seconds:
        times["prepare"] = prepare_seconds
    return result
