"""The planner against an independent whole-torus oracle (test/oracles/torus_oracle.py): on every scene
the oracle decides, the planner never answers the other way."""
import math

import numpy as np
import pytest

from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.scenario_file import Scenario, load_scenario
from fibration_ros.core.scene import Arm, PolygonObstacle, Query, Scene
from oracles.independent_checker import Clearance
from oracles.torus_oracle import classify_cells, decide, generated_scene, generated_scenes

SCENARIOS = "../shared/scenarios"
TARGETS = "../shared/targets"
ORACLE_CELLS = 120       # per joint: 1.7M cells for 3R, about a second each
PLANNER_BUDGET = 10.0    # s


def polygons_3r() -> Scenario:
    """A 3R arm with thick links among a box, a concave polygon and a ring with a hole."""
    obstacles = (PolygonObstacle(((0.8, 0.8), (1.4, 0.8), (1.4, 1.3), (0.8, 1.3))),
                 PolygonObstacle(((-1.5, -0.2), (-0.6, -0.2), (-0.6, 0.5), (-0.9, 0.5), (-0.9, 0.1), (-1.5, 0.1))),
                 PolygonObstacle(((0.2, -2.0), (1.4, -2.0), (1.4, -0.8), (0.2, -0.8)),
                                 (((0.5, -1.7), (1.1, -1.7), (1.1, -1.1), (0.5, -1.1)),)))
    return Scenario("polygons_3r", Scene(Arm((1.0, 1.0, 0.6), link_radius=0.03), obstacles),
                    Query((0.3, 1.2, 0.5), (-1.6, -1.0)))


@pytest.mark.parametrize("name", ["paper_3r", "caged_link3_3r", "polygons_3r"])
def test_the_oracle_cells_are_what_they_claim(name):
    """Configurations drawn inside certainly blocked cells collide, inside certainly free cells
    they are free (checked with the independent clearance)."""
    scenario = {"paper_3r": lambda: load_scenario(f"{SCENARIOS}/paper_3r.yaml"), "polygons_3r": polygons_3r,
                "caged_link3_3r": lambda: load_scenario(f"{TARGETS}/caged_link3_3r.yaml")}[name]()
    cells = 40
    blocked, free, _, _ = classify_cells(scenario, cells)
    assert blocked.any() and free.any() and not (blocked & free).any()
    rng = np.random.default_rng(5)
    step = 2 * math.pi / cells
    clearance = Clearance(scenario.scene)
    for mask, colliding in [(blocked, True), (free, False)]:
        chosen = np.argwhere(mask)[rng.integers(0, int(mask.sum()), 3000)]
        q = -math.pi + (chosen + rng.uniform(0, 1, chosen.shape)) * step
        c = clearance.of(q)
        assert ((c <= 0) if colliding else (c > 0)).all()


def test_the_oracle_proves_the_3r_scenarios():
    assert decide(load_scenario(f"{TARGETS}/caged_link3_3r.yaml"), 160) == "infeasible"
    assert decide(load_scenario(f"{SCENARIOS}/paper_3r.yaml"), 160) == "feasible"
    assert decide(load_scenario(f"{SCENARIOS}/out_of_reach_3r.yaml"), ORACLE_CELLS) == "infeasible"


@pytest.mark.parametrize("family", ["caged_link", "trapped_arm", "cluttered"])
def test_the_planner_never_contradicts_the_oracle(family):
    decided = 0
    for scenario in generated_scenes(family, 4):
        oracle = decide(scenario, ORACLE_CELLS)
        if oracle is None:
            continue
        decided += 1
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=PLANNER_BUDGET)
        assert result.status.value in (oracle, "unknown"), f"{scenario.name}: oracle {oracle}, {result.message}"
    assert decided, f"the oracle decided none of the {family} scenes: the test would prove nothing"


def test_the_planner_decides_the_caged_link_target():
    scenario = load_scenario(f"{TARGETS}/caged_link3_3r.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=PLANNER_BUDGET)
    assert result.status.value == scenario.expect == "infeasible", result.message


def test_a_local_refinement_decides_what_the_default_chain_leaves_unknown():
    """caged_link_3r_1: at the default resolution the start's sets reach the goal (unknown, with
    what each stage left undecided); one level finer, restricted to those sets, R_3R no longer
    does. The oracle, sharing no code with the planner, agrees that no motion exists."""
    scenario = generated_scene("caged_link", 1)
    coarse = FibrationPlanner(scenario.scene, max_refinements=0).plan(scenario.query, time_budget=2.0)
    assert coarse.status.value == "unknown", coarse.message
    level = coarse.tried[0]
    assert level["level"] == 0 and level["base_grid"] == Resolution().base_grid
    assert len(level["stage_distances"]) == 3 and level["stage_distances"][-1] <= scenario.query.goal_tolerance
    assert "undecided: R_1R..R_3R lie" in coarse.message
    refined = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=PLANNER_BUDGET)
    assert refined.status.value == "infeasible", refined.message
    evidence = refined.certificate.evidence
    assert evidence["base_grid"] == 2 * Resolution().base_grid
    assert evidence["stage_within_lattice_cell"] == Resolution().lattice_cell
    assert decide(scenario, 160) == "infeasible"
