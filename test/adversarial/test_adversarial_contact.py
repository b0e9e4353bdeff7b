"""Hair-gap rings round the goal and polygons touching the base (test/adversarial/run_contact.py
at a modest size): a ring with an open channel (down to 1e-12 m) is never proved infeasible.

Full sweep: PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_contact.py --count 25 --budget 0.5
"""

import pytest

from adversarial import attack  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402


def first_ring(seed, n, gap, tiles):
    made = None
    while made is None:
        made = attack.ring_scene(seed, n, gap=gap, tiles=tiles)
        seed += 1000
    return made


@pytest.mark.parametrize("gap", [-1e-9, 1e-12, 1e-9, 1e-6, 0.04])
@pytest.mark.parametrize("tiles", [False, True], ids=["circles", "tiles"])
def test_rings_with_hair_channels(gap, tiles):
    scenario, witness, truth = first_ring(int(gap * 1e12) % 97, 3, gap, tiles)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
    wrong = attack.referee(scenario, result, {}, witness=witness, witness_budget=0)
    assert wrong is None, (wrong, truth, attack.harness.scenario_yaml(scenario))


@pytest.mark.parametrize("n, seed", [(2, 0), (3, 1), (3, 2)])
def test_polygons_touching_the_base(n, seed):
    scenario = None
    while scenario is None:
        scenario = attack.base_vertex_scene(seed, n)
        seed += 1000
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
    wrong = attack.referee(scenario, result, {}, oracle_cells={2: 100, 3: 32}, witness_budget=0.3)
    assert wrong is None, (wrong, attack.harness.scenario_yaml(scenario))


@pytest.mark.parametrize("seed", [2, 14, 36])   # seeds whose answer is a stage-3 proof
def test_caged_last_links(seed):
    scenario = attack.caged_scene(seed, 3)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=1.0)
    wrong = attack.referee(scenario, result, {}, oracle_cells={3: 40}, witness_budget=0.5)
    assert wrong is None, (wrong, attack.harness.scenario_yaml(scenario))
