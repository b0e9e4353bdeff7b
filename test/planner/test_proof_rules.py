"""Each of the planner's proof rules (planner/proof_rules), run directly: it proves the case built
for it, at its stage and with its evidence, and proves nothing on a feasible scene. Whether the
rules ever prove a feasible problem infeasible is asked of the oracles (test/soundness)."""
from __future__ import annotations

import numpy as np
import pytest

from fibration_ros.core.result import Reason
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Arm, Query, Scene
from fibration_ros.planner import FibrationPlanner, proof_rules
from repo_paths import SCENARIOS, TEST

SCENES = TEST / "benchmarks" / "scenes"


def case(path):
    scenario = load_scenario(path)
    context = FibrationPlanner(scenario.scene)._run_context()
    return scenario, context, np.asarray(scenario.query.start, dtype=float)


def stats() -> dict:
    return {"time_s": {}, "stage_link_checks": 0}


FEASIBLE = SCENARIOS / "paper_3r.yaml"


@pytest.mark.parametrize("path, reason", [(SCENARIOS / "out_of_reach_3r.yaml", Reason.GOAL_BEYOND_REACH),
                                          (SCENARIOS / "ring_goal_5r.yaml", Reason.GOAL_REGION_DISCONNECTED),
                                          (FEASIBLE, None)], ids=lambda v: getattr(v, "stem", v))
def test_stage_zero(path, reason):
    scenario, context, start = case(path)
    certificate = proof_rules.stage_zero(context, scenario.query, start, context.validity.float_clearances(start)[0])
    assert (certificate and certificate.reason) == reason
    assert certificate is None or certificate.stage == 0


def test_a_start_outside_its_limits():
    arm = Arm((1.0, 1.0), ("a", "b"), 0.0, ((-1.0, 1.0), None))
    certificate = proof_rules.start_outside_limits(arm, np.array([2.0, 0.0]))
    assert certificate.reason is Reason.START_OUTSIDE_LIMITS and certificate.evidence["joints"] == ["a"]
    assert proof_rules.start_outside_limits(arm, np.array([0.5, 3.0])) is None   # b is continuous


def test_a_joint_goal_outside_the_limits_is_a_goal_rule():
    arm = Arm((1.0, 1.0), ("a", "b"), 0.0, ((-1.0, 1.0), None))
    certificate = proof_rules.goal_zero(Scene(arm, ()), Query.joints((0.0, 0.0), (2.0, 0.0), 0.01))
    assert certificate.reason is Reason.GOAL_OUTSIDE_LIMITS
    assert proof_rules.goal_zero(Scene(arm, ()), None) is None   # a point goal has no goal rules


@pytest.mark.parametrize("path, proved", [(SCENARIOS / "caged_base_5r.yaml", True), (FEASIBLE, False)],
                         ids=lambda v: getattr(v, "stem", v))
def test_link_one_s_arc(path, proved):
    scenario, context, start = case(path)
    certificate = proof_rules.link1_arc(context, scenario.query, start)
    assert (certificate is not None) == proved
    if proved:
        assert certificate.stage == 1 and "stage_link1_arc_cells" in certificate.evidence


@pytest.mark.parametrize("path, proved", [(SCENES / "caged_03r_602.yaml", True), (FEASIBLE, False)],
                         ids=lambda v: getattr(v, "stem", v))
def test_the_base_component_s_disks(path, proved):
    scenario, context, start = case(path)
    certificate = proof_rules.base_component(context, scenario.query, start, stats(), {})
    assert (certificate is not None) == proved
    if proved:
        assert certificate.stage == 2 and "stage_component_cells" in certificate.evidence


@pytest.mark.parametrize("path, proving", [(SCENES / "caged_03r_602.yaml", [2, 3]), (FEASIBLE, [])],
                         ids=lambda v: getattr(v, "stem", v))
def test_each_stage_workspace(path, proving):
    scenario, context, start = case(path)
    work = stats()
    chain = context.stages.chain(context.resolution, start, work)
    proved = [m for m in range(1, scenario.scene.arm.n + 1)
              if proof_rules.stage(scenario.scene, scenario.query, chain.get(m, work), context.resolution)]
    assert proved == proving
