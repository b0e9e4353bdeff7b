"""Attacks on the work-clock schedule (core/work_clock), the tally argument of the compiled
clearance kernel, and stage_zero's skip of the exact start-contact test.

``test_budget_holds_among_thousands_of_circles``: plan(time_budget=1) on an 8R arm among 3,506
small circles took about 6 s of wall time, 4.5 s of it in the reduced-space A*'s heuristic
(points_inside over its lattice held a points x circles table, and the build was charged to no
clock); points_inside now finds the pairs with a k-d tree, and the heuristic is charged and
skipped where the wall budget cannot hold it. The other tests guard claims that held."""
from __future__ import annotations

import importlib.util
import math
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent

from fibration_ros.core.result import Reason  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Circle  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.planner.fibration_planner import prepare_search  # noqa: E402
from adversarial import harness  # noqa: E402

WORK = HERE / "work_clock"
SLACK = 0.5   # the budget-holds check's allowance (s), generous for a loaded 2-core machine


def test_budget_holds_among_thousands_of_circles():
    """Within budget + SLACK (it took about 6.3 s on a 1 s budget, and 4.8 s on 2 s under the
    wall-clock schedule before the work clock: the heuristic's build was unbounded)."""
    scenario = load_scenario(WORK / "lift_circles_8r.yaml")
    prepare_search()
    planner = FibrationPlanner(scenario.scene)
    planner._search_checker(1.0)   # the compiled geometry, outside the plan's budget too
    began = time.perf_counter()
    result = planner.plan(scenario.query, time_budget=1.0)
    wall = time.perf_counter() - began
    assert wall <= 1.0 + SLACK, (f"plan(time_budget=1.0) took {wall:.2f} s (time_s {result.stats['time_s']}, "
                                 f"work_clock_s {result.stats.get('work_clock_s')})")


def _old_kernel():
    root = HERE.parents[1]
    source = subprocess.run(["git", "-C", str(root), "show", "12816ca:fibration_ros/search/clearance_kernel.py"],
                            capture_output=True, text=True)
    if source.returncode:
        pytest.skip("12816ca not in this clone")
    import tempfile
    path = Path(tempfile.mkdtemp(prefix="attack_kernel_")) / "old_clearance_kernel.py"
    path.write_text(source.stdout)
    spec = importlib.util.spec_from_file_location("old_clearance_kernel", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_kernel_tally_changes_no_clearance_nor_motion_verdict():
    """The kernel before the tally (12816ca) and now: bit-identical clearances, verdicts and
    evaluation counts on random and witness scenes (14,200 motions held in the full attack)."""
    from fibration_ros.search import clearance_kernel as new
    from fibration_ros.search.search_checker import MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, SearchChecker
    old = _old_kernel()
    for seed in range(6):
        made = harness.witness_scene(seed, 2 + seed % 5) if seed % 2 else harness.random_scene(seed, 2 + seed % 5)
        if made is None:
            continue
        scene = (made[0] if isinstance(made, tuple) else made).scene
        checker = SearchChecker(scene)
        arrays = checker._obstacle_arrays()
        rng = np.random.default_rng(seed)
        qa = np.ascontiguousarray(rng.uniform(-math.pi, math.pi, (200, scene.arm.n)))
        qb = np.ascontiguousarray(qa + rng.uniform(-0.6, 0.6, qa.shape))
        tally = np.zeros(1, dtype=np.int64)
        ca, cb = new.arm_clearances(qa, *arrays, tally), new.arm_clearances(qb, *arrays, tally)
        # the old kernel reads the polygons' arrays alone (no runs of edges: it measures them all)
        polygons = arrays[:7]
        np.testing.assert_array_equal(ca, old.arm_clearances(qa, *polygons))
        tail = (MIN_INTERVAL, NEAR_END_SHARE, MIN_SWEEP)
        ok_new, ev_new = new.certify_motions(qa, qb, ca, cb, checker._reach, *arrays, *tail, tally)
        ok_old, ev_old = old.certify_motions(qa, qb, ca, cb, checker._reach, *polygons, *tail)
        np.testing.assert_array_equal(ok_new, ok_old)
        assert ev_new == ev_old


def test_start_contact_skip_agrees_with_the_exact_test():
    """Generated starts touching, penetrating or a hair off an obstacle (vertex on a link or a
    joint, edge along a link, circle at the link's distance, link inside a box, 1e-4..3e3 m
    scales): where the certain clearances are all positive link_contacts finds no contact; a
    start the float positions show in contact (depth >= 0) is never answered feasible; a free
    one never START_IN_COLLISION."""
    from oracles.independent_checker import configuration_verdict, contact_depth
    from adversarial.work_clock.start_contact_attack import make
    for seed in range(40):
        made = make(seed)
        if made is None:
            continue
        scenario = made[0]
        planner = FibrationPlanner(scenario.scene)
        start = np.asarray(scenario.query.start, dtype=float)
        float_clear = planner.validity.float_clearances(start)[0]
        certain = planner.validity.certain_clearances(float_clear, start)
        if (certain > 0).all():
            assert not planner.validity.link_contacts(start)[0].any(), scenario.name
        result = planner.plan(scenario.query, time_budget=0.2)
        depth = contact_depth(scenario.scene, start)
        if result.status.value == "feasible":
            assert depth < 0, scenario.name
            assert harness.check_feasible(scenario, result) is None, scenario.name
        if result.certificate is not None and result.certificate.reason == Reason.START_IN_COLLISION:
            assert configuration_verdict(scenario.scene, start) != "free", scenario.name


@pytest.mark.parametrize("seed", [2, 7])
def test_warm_and_updated_planners_give_the_same_trajectory(seed):
    """Witness scenes: fresh, warm (stage_workspaces, then planned again) and after
    update_obstacles away and back give one trajectory (48 witness and 36 file scenes x 7
    variants held in repro_attack.py)."""
    scenario = harness.witness_scene(seed, [3, 4, 5, 6][seed % 4])[0]
    scene, query = scenario.scene, scenario.query

    def run(planner):
        result = planner.plan(query, time_budget=8.0)
        assert result.stats["time_s"]["total"] < 4.0   # not cut short by the wall
        return None if result.trajectory is None else np.asarray(result.trajectory.positions)

    first = run(FibrationPlanner(scene))
    warm = FibrationPlanner(scene)
    warm.stage_workspaces(np.asarray(query.start, dtype=float))
    moved = FibrationPlanner(scene)
    moved.plan(query, time_budget=8.0)
    moved.update_obstacles(scene.obstacles + (Circle((50.0, 50.0), 1.0, "far"),))
    moved.update_obstacles(scene.obstacles)
    for other in (run(warm), run(warm), run(moved)):
        assert (first is None) == (other is None)
        if first is not None:
            np.testing.assert_array_equal(other, first)
