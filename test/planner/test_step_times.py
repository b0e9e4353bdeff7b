"""stats.time_s lists every step of a plan that took time (the search, each refinement pass,
the stage proofs, the answer's verification), so its steps add up to the total; the stats say
how deep each stage of a refinement pass went. (Shares of a total, not timings.)"""
import json

import pytest

from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.planner import FibrationPlanner
from oracles.hard_scenes import caged_last_links, thick_link_pockets
from repo_paths import SCENARIOS, SHARED, TEST

SCENES = {
    "paper_5r": lambda: load_scenario(SCENARIOS / "paper_5r.yaml"),
    "slot_wide_5r": lambda: load_scenario(SCENARIOS / "slot_wide_5r.yaml"),
    "caged_last_link_4r": lambda: caged_last_links(4, 1, first_seed=6)[0],
    "pocket_3r": lambda: thick_link_pockets(3, 1, 0.004)[0][0],
    "family_100r_feasible": lambda: load_scenario(TEST / "benchmarks" / "scenes" / "family_100r_feasible.yaml"),
    "wide_limit_joint_goal": lambda: load_scenario(SHARED / "adversarial" / "unknown_wide_limit_joint_goal.yaml"),
}


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("budget", [0.3, 2.0])
def test_the_listed_steps_add_up_to_the_total(name, budget):
    """In a warm process (a plan of the scene before: a first plan's imports and garbage are
    the process's) with a cold planner."""
    scenario = SCENES[name]()
    FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    times = result.stats["time_s"]
    listed = sum(seconds for step, seconds in times.items() if step not in ("total", "prepare"))
    # 10 % of the total, or 20 ms where the whole plan took a few tens: a preempted thread's
    # milliseconds fall between any two steps on a loaded machine (quiet: 0.6 % unlisted)
    assert abs(times["total"] - listed) <= max(0.1 * times["total"], 0.02), (result.status, times)


def test_a_refined_proof_says_how_deep_each_stage_went_in_the_json():
    scenario = caged_last_links(4, 1, first_seed=6)[0]
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=5.0)
    assert result.status is Status.INFEASIBLE
    answer = json.loads(json.dumps(result.to_json_dict()))
    passes = answer["stats"]["refinement_passes"]
    assert passes and passes[-1]["decided_at_stage"] == 4
    depths = [stage["depth"] for stage in passes[-1]["stages"]]
    assert len(depths) == 4 and depths[2:] == [1, 1]
    assert "refine_depth_1" in answer["stats"]["time_s"]
    certificate = answer["certificate"]
    assert certificate["stage_refined_depth"] == 1 and certificate["base_grid"] == 512
