"""URDF-loaded arms with offsets in the zero pose, refereed in URDF terms
(test/adversarial/run_urdf.py at a modest size).

Full sweep: PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_urdf.py --count 40 --budget 0.5
"""

import pytest

from adversarial import attack  # noqa: E402
from adversarial import run_urdf  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5])   # seed 0, 5: the packaged planar_5r.urdf
def test_urdf_arms(seed):
    made = None
    while made is None:
        made = run_urdf.urdf_case(seed)
        seed += 1000
    scenario, urdf = made
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.4)
    wrong = attack.referee(scenario, result, {}, witness_budget=0.3)
    if wrong is None and result.status.value == "feasible":
        wrong = run_urdf.check_in_urdf_terms(scenario, result, *urdf)
    assert wrong is None, wrong


def test_the_urdf_referee_refuses_a_trajectory_through_an_obstacle():
    """The URDF-terms check can fail: a plan made without the obstacle, checked with it."""
    import dataclasses
    from fibration_ros.core.scene import Circle, Scene
    scenario, urdf = run_urdf.urdf_case(1)
    empty = dataclasses.replace(scenario, scene=Scene(scenario.scene.arm, ()))
    result = FibrationPlanner(empty.scene).plan(empty.query, time_budget=0.4)
    assert result.status.value == "feasible"
    parsed, chain = urdf[0], urdf[1]
    middle = result.trajectory.positions[len(result.trajectory.positions) // 2]
    elbow = run_urdf.urdf_points(chain, parsed.to_urdf(middle))[0, 1]
    blocked = dataclasses.replace(empty, scene=Scene(empty.scene.arm, (Circle(tuple(elbow), 0.01, "on_the_path"),)))
    assert run_urdf.check_in_urdf_terms(blocked, result, *urdf) is not None
