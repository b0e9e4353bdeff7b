"""The benchmark's OMPL peer decides collisions exactly as the independent checker does.

numba and ompl are benchmark-only extras (`pip install -e .[bench]`); CI installs only
.ci/requirements.txt, so there the tests that need them are skipped, and say why. The scene
generators need neither and always run.
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent

from benchmarks import scene_classes  # noqa: E402
from oracles.independent_checker import Clearance, check_trajectory, joint_positions  # noqa: E402

from fibration_ros.core.scenario_file import load_scenario, parse_scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402
from repo_paths import SCENARIOS as SCENARIO_DIR  # noqa: E402

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml")) + [
    HERE / "scenes" / f"{name}.yaml"
    for name in ("ompl_corridor_10", "ompl_horn_10", "family_20r_infeasible", "trapped_05r_feasible")]
MISSING = [m for m in ("numba", "ompl") if importlib.util.find_spec(m) is None]
needs_extras = pytest.mark.skipif(
    bool(MISSING), reason=f"benchmark-only extras not installed ({', '.join(MISSING)}): "
                          "pip install -e .[bench]; CI installs only .ci/requirements.txt")


def _configurations(scenario, rng, count=1500) -> np.ndarray:
    """Uniform configurations plus ones close to contact (bisected between a free and a blocked one)."""
    clearance = Clearance(scenario.scene)
    uniform = rng.uniform(-math.pi, math.pi, (count, scenario.scene.arm.n))
    values = clearance.of(uniform)
    free, blocked = uniform[values > 0][:100], uniform[values <= 0][:100]
    pairs = min(len(free), len(blocked))
    low, high = free[:pairs].copy(), blocked[:pairs].copy()
    for _ in range(20):  # the straight segment between them crosses the boundary somewhere
        middle = 0.5 * (low + high)
        hit = clearance.of(middle) <= 0
        high[hit], low[~hit] = middle[hit], middle[~hit]
    return np.vstack([uniform, low, high])


@needs_extras
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_compiled_predicate_equals_the_checker(path):
    from benchmarks.compiled_collision import CompiledModel
    scenario = load_scenario(path)
    q = _configurations(scenario, np.random.default_rng(7))
    reference = Clearance(scenario.scene).of(q)
    model = CompiledModel(scenario.scene)
    compiled = np.array([model.collides(c) for c in q])
    # slot_wide_5r and slot_thick_5r are among the scenarios: thick links are compared too.
    # Within 1e-9 of contact the two may round differently; exact zeros (a segment inside a
    # polygon) are not ties and are compared.
    decided = ~((np.abs(reference) < 1e-9) & (reference != 0))
    assert decided.sum() > 0.99 * len(q)
    disagree = np.flatnonzero(decided & (compiled != (reference <= 0)))
    assert not len(disagree), f"{len(disagree)} disagreements, first at {q[disagree[0]].tolist()}"
    near = np.abs(reference) < 1e-3
    assert near.sum() >= 10, "the bisection should have produced configurations near contact"


@needs_extras
@pytest.mark.parametrize("name", ["paper_5r", "slot_wide_5r"])
def test_motion_check_never_blocks_a_motion_the_checker_proves_free(name):
    from benchmarks.compiled_collision import CompiledModel
    scenario = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    model = CompiledModel(scenario.scene)
    clearance = Clearance(scenario.scene)
    rng = np.random.default_rng(3)
    starts = rng.uniform(-math.pi, math.pi, (400, scenario.scene.arm.n))
    starts = starts[clearance.of(starts) > 0][:60]
    verdicts = []
    for a in starts:
        b = a + rng.uniform(-0.4, 0.4, a.shape)
        tip = joint_positions(scenario.scene.arm.link_lengths, b)[-1]  # the checker needs a goal: b's tip
        proved = check_trajectory(scenario.scene, Query(tuple(a), tuple(tip), 0.01), np.stack([a, b])).ok
        sampled = model.motion_free(a, b, 0.002)
        assert not (proved and not sampled), f"free motion {a.tolist()} -> {b.tolist()} reported blocked"
        verdicts.append((proved, sampled))
    assert any(not p for p, _ in verdicts) and any(p for p, _ in verdicts)  # both kinds were seen


@needs_extras
def test_peer_paths_pass_the_checker():
    from benchmarks import ompl_peer
    scenario = load_scenario(SCENARIO_DIR / "paper_3r.yaml")
    ompl_peer.warm_up()
    run = ompl_peer.plan(scenario.scene, scenario.query, "RRTConnect", 5.0, seed=1)
    assert run.outcome == "feasible", run.detail
    for positions in (run.positions, run.simplified):
        report = check_trajectory(scenario.scene, scenario.query, positions)
        assert report.ok, report.detail
    steps = np.abs(np.diff(run.simplified, axis=0)).max(axis=1).sum()
    assert steps <= np.abs(np.diff(run.positions, axis=0)).max(axis=1).sum() + 1e-9


def test_trapped_scenes_are_what_they_claim():
    feasible = parse_scenario(scene_classes.trapped_feasible(3, 403))
    infeasible = parse_scenario(scene_classes.trapped_infeasible(3, 503))
    for scenario in (feasible, infeasible):
        start = np.array(scenario.query.start)[None]
        gap = Clearance(scenario.scene).of(start)[0]
        assert 0 < gap < scene_classes.TRAP_GAP[1] + 1e-9, "the start arm is free and hugged"
    assert feasible.expect == "feasible" and infeasible.expect == "infeasible"
