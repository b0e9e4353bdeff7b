"""The order of a query's work (planner/query_run, planner/chain_attempt), read off what each run
recorded: the stage-0 rules and link 1's arc before any search or stage, the cheap searches
before the base occupancy, the base stage's proofs before any lift, the lifts and what each
level left undecided only when nothing cheaper answered."""
from __future__ import annotations

from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.planner import FibrationPlanner
from repo_paths import SCENARIOS, TEST


def plan(path, budget: float = 5.0):
    scenario = load_scenario(path)
    return FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)


def steps(result) -> set[str]:
    return set(result.stats["time_s"]) - {"total", "prepare"}


def test_stage_zero_and_link_one_answer_before_any_search_or_stage():
    beyond = plan(SCENARIOS / "out_of_reach_3r.yaml")
    assert (beyond.certificate.stage, beyond.reason) == (0, Reason.GOAL_BEYOND_REACH)
    pinned = plan(SCENARIOS / "caged_base_5r.yaml")   # link 1 cannot turn far enough
    assert pinned.certificate.stage == 1 and "stage_link1_arc_cells" in pinned.certificate.evidence
    for result in (beyond, pinned):
        assert steps(result) == {"trivial_checks"} and "search" not in result.stats


def test_an_easy_query_is_answered_before_the_base_occupancy():
    result = plan(TEST / "benchmarks" / "scenes_search" / "easy_005r.yaml")
    assert result.status is Status.FEASIBLE
    assert "base_occupancy" not in steps(result) and "stages" not in steps(result)
    assert {"first_path", "verify"} <= steps(result)


def test_the_base_stage_s_proofs_come_before_any_lift():
    result = plan(TEST / "benchmarks" / "scenes" / "caged_03r_602.yaml")
    assert result.certificate.stage == 2 and "stage_component_cells" in result.certificate.evidence
    assert "base_occupancy" in steps(result) and "stages" not in steps(result)


def test_neither_a_path_nor_a_proof_runs_the_lifts_and_says_what_each_level_left():
    # a ring of circles round the goal with a gap of 1e-9 m
    result = plan(TEST / "adversarial" / "hair_gaps" / "ring_circles_hair_1e-09_3r.yaml", budget=1.0)
    assert result.status is Status.UNKNOWN and result.reason is Reason.TIMEOUT
    assert "stages" in steps(result) and len(result.stats["stage_cells"]) == 3
    assert result.tried[0]["level"] == 0 and result.tried[0]["stage_distances"]
