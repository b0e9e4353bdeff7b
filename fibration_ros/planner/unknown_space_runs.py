"""The checks an ``UnknownSpacePlanner`` puts a model's trajectory through, and its two orders of
runs (``two_sided``, ``one_sided``).

A model's planner certified its trajectory's blends against that model's INNER cells. Each
trajectory is verified again as a controller executes it (its points' straight motions and the
cubic and quintic interpolation between them: ``verify_interpolated``) against what it must
avoid: the model's OUTER cells, or every occupied and unknown cell. When its blended motion is
not clear of them, the motion that stops at every corner of its verified path is tried: it
follows the path's straight motions exactly, which the path's own verification (with the
search's margin) kept clear, while a blend may reach into cells of the other model. A motion
that crosses unknown cells stops at its corners, so the cells ``grid_sweep`` names along its
straight motions hold every cell it may cross.
"""
from __future__ import annotations

import time

import numpy as np

from fibration_ros.core.grid_obstacles import Side
from fibration_ros.core.grid_sweep import cells_report, swept_cells
from fibration_ros.core.kinematics import link_displacement_bounds
from fibration_ros.core.occupancy_grid import UnknownSpace
from fibration_ros.core.result import PlanResult, Reason, Status, Trajectory
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker, Verification, verify_trajectory
from fibration_ros.core.verify_interpolated import with_interpolation
from fibration_ros.planner import unknown_space_answers as answers

# the free model's share of a two-sided budget (the obstacle model gets the rest)
FREE_MODEL_SHARE = 2 / 3


def executed(scene: Scene, trajectory: Trajectory) -> Verification:
    """The trajectory as a controller executes it, among ``scene``'s obstacles."""
    return with_interpolation(scene, verify_trajectory(scene, trajectory.positions), *trajectory.motion())


def stopping_at_corners(trajectory: Trajectory, options: dict) -> Trajectory:
    return Trajectory.timed(trajectory.joint_names, trajectory.path, options.get("max_joint_velocity", 1.0),
                            options.get("max_joint_acceleration"), options.get("max_joint_jerk"))


def clear_of(result: PlanResult, scene: Scene, options: dict, blended: bool = True) -> Trajectory | None:
    """The answer's trajectory when its motion is clear of ``scene``'s obstacles (``blended``
    False: the one that stops at every corner of its path, if that is), else None."""
    if blended and executed(scene, result.trajectory).ok:
        return result.trajectory
    stopping = stopping_at_corners(result.trajectory, options)
    return stopping if executed(scene, stopping).ok else None


def with_trajectory(result: PlanResult, trajectory: Trajectory | None, what: str) -> PlanResult:
    """``result`` answering with ``trajectory`` (its message re-counted, the planner's clearance
    kept), or ``unknown`` when there is none (``what`` it met)."""
    if trajectory is None:
        note = f"its trajectory meets {what}"
        return PlanResult(Status.UNKNOWN, result.joint_names, unknown_reason=Reason.SEARCH_EXHAUSTED,
                          tried=[*result.tried, {"outcome": note}], stats=result.stats, message=f"unknown: {note}")
    if trajectory is not result.trajectory:
        clearance = result.message[result.message.index(", min clearance"):]
        result.message = (f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                          f"{trajectory.time_from_start[-1]:.2f} s{clearance}")
        result.trajectory = trajectory
    return result


def crossed_cells(planner, result: PlanResult) -> dict:
    """The unknown cells the trajectory's straight motions may cross (``grid_sweep``), swept only
    along the motions whose ends' clearances to every cell do not certify them clear."""
    positions, arm = result.trajectory.positions, planner.scene.arm
    every_cell = planner.model_scene(UnknownSpace.OBSTACLE, Side.OUTER)
    clearances = ArmChecker(every_cell, exact_within=VERIFY_EXACT_WITHIN).link_clearances(positions)
    moved = link_displacement_bounds(arm.link_lengths, np.diff(positions, axis=0))
    uncertain = ~(clearances[:-1] + clearances[1:] > moved).all(axis=1)
    grid_obstacles = planner.grid_obstacles
    met, leaves = swept_cells(grid_obstacles.grid, grid_obstacles.unknown, arm, positions, uncertain)
    return {**cells_report(grid_obstacles.grid, met), "leaves_grid": leaves}


def free_motion(planner, result: PlanResult, options: dict) -> tuple[PlanResult, dict | None]:
    """The free model's feasible answer checked: (the answer with a motion clear of every
    occupied and unknown cell, None), or (the answer with its motion stopping at every corner,
    clear of the occupied cells, and the unknown cells it crosses), or (unknown, None)."""
    began = time.perf_counter()
    every = clear_of(result, planner.model_scene(UnknownSpace.OBSTACLE, Side.OUTER), options)
    crossed = None
    if every is not None:
        result = with_trajectory(result, every, "")
    else:
        result = with_trajectory(result, clear_of(result, planner.model_scene(UnknownSpace.FREE, Side.OUTER), options,
                                                  blended=False), "the occupied cells' outer bound")
        if result.status is Status.FEASIBLE:
            crossed = crossed_cells(planner, result)
    result.stats["time_s"]["unknown_cells_check"] = time.perf_counter() - began
    return result, crossed


def one_sided(planner, model: UnknownSpace, query: Query, result: PlanResult, options: dict) -> PlanResult:
    """The answer of one model's run (``result``)."""
    sides, grid = [answers.side_summary(model, result)], planner.grid_obstacles.summary()
    if result.status is Status.INFEASIBLE:
        return answers.infeasible(result, planner.scene.arm, query, model, planner.model, sides, grid)
    if result.status is Status.FEASIBLE and model is UnknownSpace.OBSTACLE:
        result = with_trajectory(result, clear_of(result, planner.model_scene(model, Side.OUTER), options),
                                 "the cells' outer bound")
    elif result.status is Status.FEASIBLE:
        result, crossed = free_motion(planner, result, options)
        if result.status is Status.FEASIBLE:
            return answers.feasible(result, planner.model, sides, grid, crossed)
    if result.status is Status.FEASIBLE:
        return answers.feasible(result, planner.model, sides, grid)
    return answers.undecided(planner.scene.arm, [(model, result)], planner.model, sides, grid)


def two_sided(planner, query: Query, budget: float, wall: float, options: dict) -> PlanResult:
    """The free model for up to FREE_MODEL_SHARE of the budget, then, unless it decided, the
    obstacle model for the rest (the whole less the work the first run did, on its work clock)."""
    arm, grid = planner.scene.arm, planner.grid_obstacles.summary()
    free = planner.run(UnknownSpace.FREE, query, FREE_MODEL_SHARE * budget, FREE_MODEL_SHARE * wall, options)
    sides = [answers.side_summary(UnknownSpace.FREE, free)]
    if free.status is Status.INFEASIBLE:
        return answers.infeasible(free, arm, query, UnknownSpace.FREE, planner.model, sides, grid)
    crossed = None
    if free.status is Status.FEASIBLE:
        free, crossed = free_motion(planner, free, options)
        if free.status is Status.FEASIBLE and crossed is None:
            return answers.feasible(free, planner.model, sides, grid)
    spent_work = free.stats.get("work_clock_s", FREE_MODEL_SHARE * budget)
    spent_wall = free.stats["time_s"]["unknown_space_run"] + free.stats["time_s"].get("unknown_cells_check", 0.0)
    obstacle = planner.run(UnknownSpace.OBSTACLE, query, max(1e-3, budget - spent_work),
                           max(1e-3, wall - spent_wall), options)
    if obstacle.status is Status.FEASIBLE:
        obstacle = with_trajectory(obstacle, clear_of(obstacle, planner.model_scene(UnknownSpace.OBSTACLE, Side.OUTER),
                                                      options), "the cells' outer bound")
    sides.append(answers.side_summary(UnknownSpace.OBSTACLE, obstacle))
    if obstacle.status is Status.FEASIBLE:
        return answers.feasible(obstacle, planner.model, sides, grid)
    if free.status is Status.FEASIBLE:
        return answers.depends_on_unknown_space(arm, free, crossed, sides, grid)
    return answers.undecided(arm, [(UnknownSpace.FREE, free), (UnknownSpace.OBSTACLE, obstacle)], planner.model,
                             sides, grid)
