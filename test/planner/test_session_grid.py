"""A planning session among an occupancy grid (planner/session with a GridInput), on the shared
feasible map with the real planner: the two-sided answer and the decided one again; a new grid
whose change lies away from the trajectory keeps it, and rebuilds only the tiles it touches;
unknown cells ahead of the arm invalidate it under two_sided (it must stay clear of unknown
cells) but not under free; the replan that repairs the blocked rest is clear of every occupied
and unknown cell; a start in occupied cells is answered unknown, naming them; the stage cells are
the free model's."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from oracles.independent_checker import check_interpolated
from oracles.occupancy_maps import squares_scene

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.occupancy_grid import UnknownSpace, occupancy_grid
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.plan_request import GridInput, PlanRequest
from fibration_ros.planner.recheck import Verdict
from fibration_ros.planner.session import PlanningSession, RecheckRequest
from repo_paths import SHARED

SCENARIO = load_scenario(SHARED / "maps" / "occ_3r_022_feasible.yaml")
GRID = SCENARIO.occupancy.grid


def grid_input(data=None, model=UnknownSpace.TWO_SIDED) -> GridInput:
    data = GRID.data if data is None else data
    grid = occupancy_grid(GRID.resolution, (GRID.origin_x, GRID.origin_y, GRID.origin_yaw), GRID.width, GRID.height,
                          np.asarray(data).reshape(-1))
    return GridInput(grid, unknown_space=model)


def request(occupancy: GridInput, start=None, seed: int = 0) -> PlanRequest:
    query = SCENARIO.query if start is None else dataclasses.replace(SCENARIO.query, start=tuple(map(float, start)))
    return PlanRequest(SCENARIO.scene, Resolution(), query, 1.0, seed=seed, budget=Budget.starting_now(5.0),
                       occupancy=occupancy)


def recheck(occupancy: GridInput, start) -> RecheckRequest:
    return RecheckRequest(SCENARIO.scene, tuple(start), request(occupancy, start), frozenset({"obstacles"}),
                          auto_replan=True, occupancy=occupancy)


def cells_about(point, half: int) -> tuple[slice, slice]:
    column, row = np.floor(GRID.to_grid(np.asarray(point))).astype(int)
    return slice(row - half, row + half + 1), slice(column - half, column + half + 1)


def blocked_squares(data):
    frame = (GRID.resolution, (GRID.origin_x, GRID.origin_y, GRID.origin_yaw))
    return squares_scene(SCENARIO.scene.arm, (data >= 65) | (data < 0), *frame)


@pytest.fixture
def planned():
    """A session that answered the shared feasible map two-sided, and that trajectory."""
    session = PlanningSession()
    answer = session.plan(request(grid_input()))
    result = answer.result
    assert result.status is Status.FEASIBLE, result.message
    assert result.stats["unknown_space"]["holds_for"] == "any"
    return session, result.trajectory


def test_the_two_sided_answer_passes_corners_and_is_given_again(planned):
    session, trajectory = planned
    again = session.plan(request(grid_input()))
    assert again.again and np.array_equal(again.result.trajectory.positions, trajectory.positions)
    # one occupied cell where the straight motion's wrist passes: a detour with a corner, which
    # the motion passes on a blend verified as executed against the cells' outer side
    path = trajectory.path
    wrist = joint_positions(SCENARIO.scene.arm.link_lengths, (path[0] + path[-1]) / 2)[2]
    data = GRID.data.copy()
    data[cells_about(wrist, 0)] = 100
    result = PlanningSession().plan(request(grid_input(data))).result
    assert result.status is Status.FEASIBLE and result.stats["unknown_space"]["holds_for"] == "any"
    assert result.trajectory.corners["blended"] >= 1
    report = check_interpolated(blocked_squares(data), SCENARIO.query, *result.trajectory.motion())
    assert report.ok, report.detail


def test_a_change_away_from_the_trajectory_keeps_it_and_touches_few_tiles(planned):
    session, trajectory = planned
    data = GRID.data.copy()
    data[2:8, 2:8] = 100   # a corner of the map, beyond the reach of most tiles
    midway = trajectory.positions[len(trajectory.positions) // 2]
    verdict = session.recheck(recheck(grid_input(data), midway))
    assert verdict.verdict is Verdict.KEPT
    tiles = session.planners.grid_obstacles(grid_input(data), SCENARIO.scene.arm).summary()["tiles"]
    assert tiles["obstacle_model_built"] <= 4 < tiles["count"]


def _unknown_ahead(trajectory, model=UnknownSpace.TWO_SIDED):
    """A grid with a blob of unknown cells on the tip's path three quarters along."""
    ahead = trajectory.positions[3 * len(trajectory.positions) // 4]
    tip = joint_positions(SCENARIO.scene.arm.link_lengths, ahead)[-1]
    data = GRID.data.copy()
    data[cells_about(tip, 1)] = -1
    return grid_input(data, model), data


def test_unknown_cells_ahead_invalidate_the_trajectory_and_the_replan_avoids_them(planned):
    session, trajectory = planned
    occupancy, data = _unknown_ahead(trajectory)
    midway = trajectory.positions[len(trajectory.positions) // 2]
    verdict = session.recheck(recheck(occupancy, midway))
    assert verdict.verdict is Verdict.INVALIDATED and verdict.from_arm
    answer = session.replan(request(occupancy, midway))
    result = answer.result
    assert result.status is Status.FEASIBLE, result.message
    assert result.stats["unknown_space"]["holds_for"] == "any"
    assert result.stats["repair"]["outcome"] != "not tried"
    query = dataclasses.replace(SCENARIO.query, start=tuple(map(float, midway)))
    report = check_interpolated(blocked_squares(data), query, *result.trajectory.motion())
    assert report.ok, report.detail


def test_under_the_free_model_unknown_cells_ahead_keep_a_trajectory(planned):
    session, _ = planned
    first = session.plan(request(grid_input(model=UnknownSpace.FREE))).result
    assert first.status is Status.FEASIBLE
    occupancy, _ = _unknown_ahead(first.trajectory, UnknownSpace.FREE)
    midway = first.trajectory.positions[len(first.trajectory.positions) // 2]
    assert session.recheck(recheck(occupancy, midway)).verdict is Verdict.KEPT


def test_a_start_in_occupied_cells_is_answered_unknown_naming_them():
    start = np.asarray(SCENARIO.query.start)
    elbow = joint_positions(SCENARIO.scene.arm.link_lengths, start)[1]
    data = GRID.data.copy()
    data[cells_about(elbow, 0)] = 100   # the arm's own elbow, as a sensor that sees the arm marks it
    result = PlanningSession().plan(request(grid_input(data))).result
    assert result.status is Status.UNKNOWN and result.unknown_reason is Reason.START_IN_OCCUPIED_CELLS
    cells = result.stats["unknown_space"]["start_cells"]
    assert cells["cells"] >= 1 and "occupied cells of the grid" in result.message
    rows, columns = cells_about(elbow, 0)
    assert [columns.start, rows.start, columns.stop, rows.stop] in cells["rectangles"]


def test_the_stage_cells_among_a_grid_are_the_free_models(planned):
    session, _ = planned
    cells = session.stage_cells(SCENARIO.scene, Resolution(), SCENARIO.query.start, occupancy=grid_input())
    assert [c.stage for c in cells] == [1, 2, 3] and all(c.cell_count > 0 for c in cells)
    free_model = session.planners.planner(SCENARIO.scene, Resolution(), grid_input()).planner(UnknownSpace.FREE)
    assert cells[-1].cell_count == free_model.stage_workspaces(SCENARIO.query.start)[-1].cell_count
