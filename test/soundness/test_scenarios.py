"""Every shared scenario gives its expected answer; every trajectory passes the independent checker."""

import pytest

from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from oracles.independent_checker import check_trajectory
from repo_paths import SCENARIOS as SCENARIO_DIR

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))


def test_the_shared_scenarios_are_there():
    assert len(SCENARIOS) >= 7


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_gives_its_expected_answer(path):
    scenario = load_scenario(path)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=10.0)
    assert result.status.value == scenario.expect, result.message
    if result.status is Status.FEASIBLE:
        report = check_trajectory(scenario.scene, scenario.query, result.trajectory.positions)
        assert report.ok, report.detail
        assert result.certificate is None
    else:
        assert result.trajectory is None
        assert result.certificate is not None and result.certificate.reason.is_proof
        assert result.message.startswith("infeasible")


def test_caged_base_is_proved_by_the_base_stage_component():
    scenario = load_scenario(next(p for p in SCENARIOS if p.stem == "caged_base_5r"))
    result = FibrationPlanner(scenario.scene).plan(scenario.query)
    assert result.certificate.stage in (1, 2)
    assert result.certificate.evidence["goal_distance_to_stage_set"] > result.certificate.evidence["remaining_reach"]
