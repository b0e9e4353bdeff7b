"""The planning session in its child process (planner/planning_process): a cancelled call stops
at its next step and the child stays; a call that asks no termination condition in time is
stopped by killing the child, whose successor keeps the session's last plan; closing stops the
call under way the same way a cancel does."""
from __future__ import annotations

import time

import pytest

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, circle_obstacle
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.plan_request import PlanRequest
from fibration_ros.planner.planning_process import Cancelled, PlanningProcess, PlanningTimeout
from fibration_ros.planner.recheck import Verdict
from fibration_ros.planner.session import RecheckRequest
from repo_paths import SCENARIOS, TEST

PAPER = load_scenario(SCENARIOS / "paper_3r.yaml")
# a ring of circles round the goal with a gap of 1e-9 m: neither a path nor a proof, so a plan
# takes its whole budget, asking its termination condition all along
UNDECIDED = load_scenario(TEST / "adversarial" / "hair_gaps" / "ring_circles_hair_1e-09_3r.yaml")
# stages this fine take the base stage seconds and a lift minutes; the markers' workspaces
# (``stage_cells``) build them asking nothing within a stage (a plan's stages ask the deadline)
FINE = Resolution(base_grid=2048, lattice_cell=0.005, fiber_samples=1024, search_step=0.05)


def request(scenario, seconds: float, resolution: Resolution = Resolution()) -> PlanRequest:
    return PlanRequest(scenario.scene, resolution, scenario.query, 1.0, budget=Budget.starting_now(seconds))


def call_plan(process: PlanningProcess, plan: PlanRequest):
    return process.call("plan", plan, wall_deadline=plan.budget.wall_deadline)


@pytest.fixture(scope="module")
def process():
    process = PlanningProcess()
    process.wait_ready()
    yield process
    process.close()
    process.discard()


def cancel_after(process: PlanningProcess, seconds: float) -> None:
    import threading

    threading.Timer(seconds, process.cancel).start()


def test_a_cancelled_call_stops_at_its_next_step_and_the_child_stays(process):
    pid = process.pid
    cancel_after(process, 0.3)
    began = time.monotonic()
    with pytest.raises(Cancelled):
        call_plan(process, request(UNDECIDED, 30.0))
    assert time.monotonic() - began < 1.0
    assert process.pid == pid
    assert call_plan(process, request(PAPER, 5.0)).result.status is Status.FEASIBLE


def test_a_call_past_its_deadline_in_a_step_that_asks_nothing_kills_the_child_whose_successor_keeps_the_last_plan(process):
    first = call_plan(process, request(PAPER, 5.0))
    positions = first.result.trajectory.positions
    pid = process.pid
    began = time.monotonic()
    with pytest.raises(PlanningTimeout):
        process.call("stage_cells", UNDECIDED.scene, FINE, UNDECIDED.query.start, wall_deadline=began + 0.3)
    assert time.monotonic() - began < 0.3 + 1.0 + 1.0
    process.wait_ready()
    assert process.pid != pid
    # the new child's session re-checks the trajectory the old one answered last
    tip_ahead = positions[3 * len(positions) // 4]
    from fibration_ros.core.kinematics import tip_position
    blocked = Scene(PAPER.scene.arm, PAPER.scene.obstacles + (circle_obstacle(
        tuple(map(float, tip_position(PAPER.scene.arm.link_lengths, tip_ahead))), 0.05, "ahead"),))
    check = RecheckRequest(blocked, tuple(positions[0]), None, frozenset({"obstacles"}), auto_replan=True)
    recheck = process.call("recheck", check, wall_deadline=time.monotonic() + 10.0)
    assert recheck.verdict is Verdict.INVALIDATED


def test_closing_stops_the_call_under_way(process):
    """(Last: the module's planning process is closed after it.)"""
    import threading

    threading.Timer(0.3, process.close).start()
    began = time.monotonic()
    with pytest.raises(Cancelled):
        call_plan(process, request(UNDECIDED, 30.0))
    assert time.monotonic() - began < 1.0
