"""The hard classes (oracles/hard_scenes.py: caged last links, thick-link pockets) and the
refinement passes' proofs against the adaptive whole-box oracle (oracles/torus_octree.py),
which shares no code with the planner: a proof the oracle contradicts, or a trajectory the
independent checker rejects, fails; so does a hard scene left undecided."""
import numpy as np
import pytest

from fibration_ros.core.result import Status
from fibration_ros.planner import FibrationPlanner, Resolution
from oracles import torus_octree, torus_oracle
from oracles.hard_scenes import caged_last_links, thick_link_pockets
from oracles.independent_checker import check_trajectory

BUDGET = 10.0   # s, generous: these are answers, not timings (test/benchmarks/hard_classes.py times them)
# a resolution coarse enough that the chain at it leaves most cages undecided: the proofs then
# come from the refinement passes
COARSE = Resolution(base_grid=128, lattice_cell=0.08, fiber_samples=32)


@pytest.mark.parametrize("n, seeds", [(3, (0, 1)), (4, (6, 19)), (5, (63,))])
def test_caged_last_links_are_proved_at_the_last_stage(n, seeds):
    """Only the last lift can prove a caged last link out of reach (the goal lies within the last
    link's reach of the start's pivot); the oracle agrees that no motion exists."""
    for seed in seeds:
        scenario = caged_last_links(n, 1, first_seed=seed)[0]
        verdict = torus_octree.decide(scenario, max_depth=6, max_nodes=3_000_000)
        assert verdict.answer == "infeasible", (scenario.name, verdict)
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=BUDGET)
        assert result.status is Status.INFEASIBLE and result.certificate.stage == n, (scenario.name, result.message)


def _refined_cases():
    cases = [s for family in ("caged_link", "trapped_arm") for s in torus_oracle.generated_scenes(family, 2, 100, n=3)]
    cases += torus_oracle.generated_scenes("caged_link", 2, 100, n=4)
    cases += caged_last_links(4, 2, first_seed=300) + caged_last_links(5, 1, first_seed=300)
    return cases


def test_proofs_of_the_refinement_passes_never_contradict_the_oracle():
    """At a coarse resolution the generated cages and trapped arms are proved by refinement
    passes (the certificate names the depth); every proof agrees with the oracle, and every
    feasible answer passes the independent checker."""
    refined = decided = 0
    for scenario in _refined_cases():
        verdict = torus_octree.decide(scenario, max_depth=6, max_nodes=3_000_000)
        result = FibrationPlanner(scenario.scene, COARSE).plan(scenario.query, time_budget=BUDGET)
        if verdict.answer is not None:
            decided += 1
            assert result.status.value in (verdict.answer, "unknown"), (scenario.name, verdict, result.message)
        if result.status is Status.FEASIBLE:
            assert check_trajectory(scenario.scene, scenario.query, result.trajectory.positions).ok
        if result.status is Status.INFEASIBLE and "refined_depth_allowed" in result.certificate.evidence:
            refined += 1
            assert result.certificate.evidence["stage_refined_depth"] >= 1
    assert decided >= 6 and refined >= 5, (decided, refined)


@pytest.mark.parametrize("n, clearance", [(3, 0.01), (4, 0.01), (4, 0.004)])
def test_a_thick_link_reaches_into_a_pocket_barely_wider_than_it(n, clearance):
    """The pocket is ``clearance`` wider than the link (4 mm: 2 mm a side, the search's own
    safety margin); its witness (the arm backed out along the last link) passes the independent
    checker, and the planner answers with a verified trajectory."""
    for scenario, witness in thick_link_pockets(n, 2, clearance):
        assert check_trajectory(scenario.scene, scenario.query, witness).ok
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=BUDGET)
        assert result.status is Status.FEASIBLE, (scenario.name, result.message)
        report = check_trajectory(scenario.scene, scenario.query, result.trajectory.positions)
        assert report.ok, report.detail


def test_a_pocket_narrower_than_the_link_is_proved_unreachable():
    """1 cm narrower than the link: the goal at the pocket's bottom lies inside the wall grown by
    the link radius, and the planner says so at stage 0."""
    for scenario, witness in thick_link_pockets(3, 2, -0.01):
        assert witness is None
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=BUDGET)
        assert result.status is Status.INFEASIBLE and result.certificate.stage == 0, result.message
        tip_in_wall = np.asarray(scenario.query.goal)
        assert result.certificate.reason.value == "goal_in_obstacle", (tip_in_wall, result.message)
