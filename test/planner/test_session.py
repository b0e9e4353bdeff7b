"""The planning session without ROS (planner/session), on the paper's 3R scene with the real
planner: the decided answer given again for the very same request, the re-check's verdicts
(kept from where the arm is, invalidated by an obstacle ahead of it, nothing to keep), the
replan that repairs an invalidated rest, the stage pictures' cells, and a cancelled call that
answers nothing and keeps the last plan."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from oracles.independent_checker import check_trajectory

from fibration_ros.core.kinematics import tip_position
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, circle_obstacle
from fibration_ros.core.termination import Terminated
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.plan_request import PlanRequest
from fibration_ros.planner.recheck import Verdict
from fibration_ros.planner.session import PlanningSession, RecheckRequest
from repo_paths import SCENARIOS

SCENARIO = load_scenario(SCENARIOS / "paper_3r.yaml")


def request(scene: Scene = SCENARIO.scene, start=None, seed: int = 0) -> PlanRequest:
    query = SCENARIO.query if start is None else dataclasses.replace(SCENARIO.query, start=tuple(map(float, start)))
    return PlanRequest(scene, Resolution(), query, 1.0, seed=seed, budget=Budget.starting_now(5.0))


def with_obstacle(obstacle) -> Scene:
    return Scene(SCENARIO.scene.arm, SCENARIO.scene.obstacles + (obstacle,))


@pytest.fixture
def planned():
    """A session that answered the scenario's query feasible, and that trajectory."""
    session = PlanningSession()
    answer = session.plan(request())
    assert answer.result.status is Status.FEASIBLE, answer.result.message
    return session, answer.result.trajectory.positions


def test_the_very_same_request_gets_the_decided_answer_again(planned):
    session, positions = planned
    again = session.plan(request())   # a budget of its own, the same inputs
    assert again.again
    np.testing.assert_array_equal(again.result.trajectory.positions, positions)
    assert not session.plan(request(seed=1)).again


def test_a_trajectory_clear_of_the_new_obstacles_is_kept_from_where_the_arm_is(planned):
    session, positions = planned
    far = with_obstacle(circle_obstacle((9.0, 9.0), 0.1, "far"))
    midway = positions[len(positions) // 2]
    check = RecheckRequest(far, tuple(midway), request(far, midway), frozenset({"obstacles"}), auto_replan=True)
    recheck = session.recheck(check)
    assert recheck.verdict is Verdict.KEPT
    assert np.abs(np.asarray(recheck.rejoined_at) - midway).max() < 1e-9
    assert session.last.scene == far and session.last.verified_from > 0
    # checked for this obstacle set already: a joint state alone asks nothing more
    assert session.recheck(dataclasses.replace(check, changes=frozenset({"start"}))).verdict is Verdict.NOTHING


def test_without_auto_replan_a_valid_trajectory_is_not_kept(planned):
    session, positions = planned
    far = with_obstacle(circle_obstacle((9.0, 9.0), 0.1, "far"))
    check = RecheckRequest(far, tuple(positions[0]), request(far), frozenset({"obstacles"}), auto_replan=False)
    assert session.recheck(check).verdict is Verdict.VALID


def test_an_obstacle_ahead_of_the_arm_invalidates_the_rest_and_the_replan_repairs_it(planned):
    session, positions = planned
    ahead = positions[3 * len(positions) // 4]
    tip = tip_position(SCENARIO.scene.arm.link_lengths, ahead)
    blocked = with_obstacle(circle_obstacle(tuple(map(float, tip)), 0.05, "ahead"))
    midway = positions[len(positions) // 2]
    check = RecheckRequest(blocked, tuple(midway), request(blocked, midway), frozenset({"obstacles"}),
                           auto_replan=True)
    recheck = session.recheck(check)
    assert recheck.verdict is Verdict.INVALIDATED and recheck.from_arm
    assert recheck.failed_segment is not None and recheck.min_clearance <= 0
    answer = session.replan(request(blocked, midway))
    assert answer.result.status is Status.FEASIBLE, answer.result.message
    assert answer.result.stats["repair"]["outcome"] != "not tried"
    query = dataclasses.replace(SCENARIO.query, start=tuple(map(float, midway)))
    report = check_trajectory(blocked, query, answer.result.trajectory.positions)
    assert report.ok, report.detail


def test_nothing_to_recheck_before_a_trajectory():
    session = PlanningSession()
    check = RecheckRequest(SCENARIO.scene, SCENARIO.query.start, request(), frozenset({"obstacles"}), True)
    assert session.recheck(check).verdict is Verdict.NOTHING


def test_a_cancelled_plan_answers_nothing_and_keeps_the_last_plan(planned):
    session, positions = planned
    last = session.last
    with pytest.raises(Terminated):
        session.plan(request(seed=2), cancelled=lambda: True)
    assert session.last is last


def test_the_stage_cells_cover_every_stage_and_a_cancelled_build_stops(planned):
    session, _ = planned
    cells = session.stage_cells(SCENARIO.scene, Resolution(), SCENARIO.query.start)
    assert [c.stage for c in cells] == [1, 2, 3]
    assert all(c.cell_count > 0 and c.rectangles for c in cells)
    with pytest.raises(Terminated):
        session.stage_cells(SCENARIO.scene, Resolution(), SCENARIO.query.start, cancelled=lambda: True)
