"""Awkward joint limits and limited-stage reach boundaries (test/adversarial/run_limits.py at a
modest size): no wrong answer, "unknown" allowed.

Full sweep: PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_limits.py --count 40 --budget 0.5
"""

import numpy as np
import pytest

from adversarial import attack  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scene import Circle, Scene  # noqa: E402

ORACLE_CELLS = {2: 120, 3: 32}


def first_made(make, seed):
    made = None
    while made is None:
        made = make(seed)
        seed += 1000
    return made


@pytest.mark.parametrize("n", [2, 3, 4])
@pytest.mark.parametrize("seed", range(3))
def test_awkward_limits(n, seed):
    scenario = first_made(lambda s: attack.limits_scene(s, n), seed)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
    wrong = attack.referee(scenario, result, {}, oracle_cells=ORACLE_CELLS, witness_budget=0.3)
    assert wrong is None, (wrong, attack.harness.scenario_yaml(scenario))


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("seed", range(4))
def test_sector_reach_boundary(n, seed):
    """The goal a hair (1e-7 .. 0.1 m) inside or outside the limited stage's exact reach."""
    scenario, witness, truth = first_made(lambda s: attack.sector_scene(s, n), seed)
    if witness is not None:
        assert attack.harness.check_trajectory(scenario.scene, scenario.query, witness)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
    wrong = attack.referee(scenario, result, {}, witness=witness, witness_budget=0)
    assert wrong is None, (wrong, truth, attack.harness.scenario_yaml(scenario))


def test_the_per_link_referee_proves_a_static_hair_gap_and_catches_a_collision():
    """Link 1 stays beside a circle 1e-9 from it while link 2 turns: the whole-arm checker
    cannot resolve that (it bisects to its 1e-7 m floor, slowly: not run here), the per-link
    bound can; the same motion with the circle 1e-9 over the link is refused."""
    arm_lengths = (1.0, 0.8)
    from fibration_ros.core.scene import Arm
    arm = Arm(arm_lengths)
    motion = np.stack([np.zeros(50), np.linspace(0.5, 2.0, 50)], axis=1)
    for offset, free in ((1e-9, True), (-1e-9, False)):
        scene = Scene(arm, (Circle((0.5, -0.3 - offset), 0.3),))
        assert (attack.per_link_motion_check(scene, motion) is None) is free
