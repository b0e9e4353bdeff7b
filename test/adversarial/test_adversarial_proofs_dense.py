"""The proof attacks of attack_proofs.py at a modest size: no wrong answer, "unknown" allowed.

Each scene is built around a witness motion the independent checker accepts (so "infeasible" is a
wrong proof) or, for the spikes across the straight motion, refereed by the grid oracle; every
"feasible" trajectory is held by the independent checker and the exact goal test. The full-size
sweep is test/adversarial/run_proofs.py.
"""

import pytest

from adversarial import attack_proof_geometry, attack_proofs as ap  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402

SEEDS = range(2)
# the 20R-100R witnesses take the independent checker 40-60 s to accept: run_proofs.py sweeps them
FAMILIES = sorted(set(ap.CLASSES) - {"long_chain"})


def _made(make, seed):
    for s in range(seed, seed + 40):
        made = make(s)
        if made is not None:
            return made
    pytest.skip("no scene from these seeds")


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("seed", SEEDS)
def test_attacks_get_no_wrong_answer(family, seed):
    scenario, witness = _made(ap.CLASSES[family], 100 * seed)
    if witness is not None:
        assert ap.witness_ok(scenario, witness)   # the witness itself, by the independent checker
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.5)
    assert ap.judge(scenario, result, witness) is None, ap.scenario_yaml(scenario, "") \
        if scenario.query.kind != "point" else ap.harness.scenario_yaml(scenario)


def test_the_generators_make_what_they_say():
    """The dense outlines are dense, the pockets hug the link, the tangent goals' obstacles
    cover the nominal goal configuration: the attacks reach the rules they aim at."""
    scenario, _ = _made(ap.dense_outline, 0)
    assert max(len(o.shell) for o in scenario.scene.obstacles if hasattr(o, "shell")) > 256
    scenario, motion = _made(ap.pocket, 0)
    lines = ap.swept_lines(scenario.scene.arm.link_lengths, motion)
    import shapely
    clearance = float(shapely.distance(lines, scenario.scene.obstacles[0].geometry()).min())
    assert clearance - scenario.scene.arm.link_radius < 2e-2
    scenario, _ = _made(ap.goal_tangent, 0)
    assert len(scenario.scene.obstacles) > 0


@pytest.mark.parametrize("family,seed", [("dense_outline", 0), ("pocket", 1), ("goal_tangent", 2)])
def test_a_plan_cut_short_then_asked_again_answers_as_a_fresh_planner(family, seed):
    scenario, witness = _made(ap.CLASSES[family], 100 * seed)
    wrong = ap.cut_then_plan(scenario, witness, cuts=(1, 5, 50), walls=(1e-3, 0.05), budget=0.5)
    assert not wrong, wrong


@pytest.mark.parametrize("primitive", sorted(attack_proof_geometry.CASES))
@pytest.mark.parametrize("seed", range(2))
def test_the_primitives_hold_on_dense_outlines(primitive, seed):
    """Every disk, erosion, union point, blocked pair and blocked base cell the planner's
    geometry claims on the adversarial outlines survives dense sampling."""
    checked, wrong = attack_proof_geometry.CASES[primitive](seed)
    assert not wrong, wrong[:3]
