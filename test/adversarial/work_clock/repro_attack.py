"""Same scene, query, seed and budget -> the same trajectory? Fresh planners, a warm planner
(stage_workspaces, an earlier plan of the same or another query), after update_obstacles away
and back. Runs the wall clock cut short (time_s.total > CUT of the budget) are excluded.

    python test/adversarial/work_clock/repro_attack.py [--budget B] [--witness N] [--files]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Circle, Query  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from adversarial import harness  # noqa: E402

CUT = 0.6


def run(planner, query, budget, seed=0):
    result = planner.plan(query, time_budget=budget, seed=seed)
    total = result.stats["time_s"]["total"]
    positions = None if result.trajectory is None else np.asarray(result.trajectory.positions)
    return result.status.value, positions, total, result.stats.get("work_clock_s")


def same(a, b):
    if a[0] != b[0]:
        return False
    if a[1] is None or b[1] is None:
        return a[1] is None and b[1] is None
    return a[1].shape == b[1].shape and np.array_equal(a[1], b[1])


def variants(scenario, budget, seed=0):
    scene, query = scenario.scene, scenario.query
    start = np.asarray(query.start, dtype=float)
    out = {}
    out["fresh"] = run(FibrationPlanner(scene), query, budget, seed)
    out["fresh2"] = run(FibrationPlanner(scene), query, budget, seed)
    warm = FibrationPlanner(scene)
    warm.stage_workspaces(start)
    out["warm_stages"] = run(warm, query, budget, seed)
    out["warm_again"] = run(warm, query, budget, seed)
    partial = FibrationPlanner(scene)
    partial.stage_workspaces(start, upto=min(3, scene.arm.n))
    out["warm_partial"] = run(partial, query, budget, seed)
    other = FibrationPlanner(scene)
    # another goal first (mirrored), then this one
    other.plan(Query(query.start, (-query.goal[0], -query.goal[1]), query.goal_tolerance), time_budget=budget, seed=seed)
    out["after_other_goal"] = run(other, query, budget, seed)
    moved = FibrationPlanner(scene)
    extra = Circle((50.0, 50.0), 1.0, "far")
    moved.update_obstacles(scene.obstacles + (extra,))
    moved.update_obstacles(scene.obstacles)
    out["update_back"] = run(moved, query, budget, seed)
    moved2 = FibrationPlanner(scene)
    moved2.plan(query, time_budget=budget, seed=seed)
    if scene.obstacles:
        moved2.update_obstacles(scene.obstacles[1:])
        moved2.plan(query, time_budget=budget, seed=seed)
        moved2.update_obstacles(scene.obstacles)
    out["plan_update_back"] = run(moved2, query, budget, seed)
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--budget", type=float, default=8.0)
    parser.add_argument("--witness", type=int, default=0)
    parser.add_argument("--files", action="store_true")
    parser.add_argument("--first", type=int, default=0)
    args = parser.parse_args()
    scenarios = []
    if args.files:
        for pattern in ["test/benchmarks/scenes_search/*.yaml", "../shared/scenarios/*.yaml",
                        "test/benchmarks/scenes/*_0[3-5]r*.yaml", "test/benchmarks/scenes/ompl_*.yaml",
                        "test/benchmarks/scenes/family_10r_feasible.yaml"]:
            for path in sorted(ROOT.glob(pattern)):
                try:
                    scenarios.append(load_scenario(path))
                except Exception as error:   # noqa: BLE001
                    print("skip", path, error)
    for seed in range(args.first, args.first + args.witness):
        made = harness.witness_scene(seed, [3, 4, 5, 6][seed % 4])
        if made:
            scenarios.append(made[0])
    differ = cut = compared = 0
    for scenario in scenarios:
        if scenario.query.kind != "point" and False:
            continue
        out = variants(scenario, args.budget)
        base = out["fresh"]
        cut_names = [k for k, v in out.items() if v[2] > CUT * args.budget]
        bad = [k for k, v in out.items() if k not in cut_names and base[2] <= CUT * args.budget and not same(base, v)]
        compared += 1
        cut += bool(cut_names)
        line = (f"{scenario.name}: {base[0]} total {base[2]:.2f} work {base[3]:.3f} "
                f"len {None if base[1] is None else len(base[1])}")
        if cut_names:
            line += f" CUT {cut_names}"
        if bad:
            differ += 1
            line += " DIFFER " + ", ".join(
                f"{k}: {out[k][0]} len {None if out[k][1] is None else len(out[k][1])} total {out[k][2]:.2f} "
                f"work {out[k][3]:.3f}" for k in bad)
        print(line, flush=True)
    print(f"compared {compared} scenarios x {len(out) - 1} variants: {differ} differ, {cut} with a cut run")


if __name__ == "__main__":
    main()
