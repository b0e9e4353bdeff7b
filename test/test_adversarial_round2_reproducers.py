"""The second adversary round's hardest cases, kept as scenario files (test/adversarial/round2/;
none was a wrong answer when found, each is a case where a wrong one would hide): every
"feasible" passes attack.check_feasible (the independent checker, per link where it cannot
resolve a hair gap), an `expect`ed answer is never contradicted, a proof of an open case
survives the referees.

Made by attack.py's base_vertex_scene(36, 2), ring_scene(0, 3, gap, tiles), caged_scene(19, 3) and
sector_scene(44, 3). Run: PYTHONPATH=$PWD /work/main/.venv/bin/python -m pytest -q test/test_adversarial_round2_reproducers.py
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import attack  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.result import Status  # noqa: E402
from fibration_ros.scene import load_scenario  # noqa: E402

REPRODUCERS = sorted((Path(__file__).resolve().parent / "adversarial" / "round2").glob("*.yaml"))


@pytest.mark.parametrize("path", REPRODUCERS, ids=[p.stem for p in REPRODUCERS])
def test_round2_reproducers(path):
    scenario = load_scenario(path)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=1.0)
    if result.status is Status.FEASIBLE:
        assert attack.check_feasible(scenario, result) is None
    if scenario.expect:
        opposite = {"feasible": Status.INFEASIBLE, "infeasible": Status.FEASIBLE}[scenario.expect]
        assert result.status is not opposite, result.certificate
    else:
        assert attack.referee(scenario, result, {}, oracle_cells={2: 100, 3: 32}, witness_budget=0.5) is None
