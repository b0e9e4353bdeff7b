"""Time cold queries (a new planner per run, in-process) on the search scenes.

    .venv/bin/python test/benchmarks/scenes_search/measure.py [--runs 3] [--budget 2.0] [names...]

Prints per scene: the answer, the median of ``stats.time_s.total`` over the runs (ms), and the
trajectory length (sum over steps of the largest joint change, rad). The easy n-R scenes (one
straight joint motion reaches the goal) are generated with the benchmark family builder and
written next to this script the first time. Numbers depend on the machine's load: quote them so.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402

SHARED = ROOT / ".." / "shared"
EASY_SIZES = (5, 7, 20, 50, 100)


def easy_scene(n: int) -> Path:
    path = HERE / f"easy_{n:03d}r.yaml"
    if not path.exists():
        from benchmarks.scenes import feasible_instance   # the bench branch's builder: a straight witness motion
        from fibration_ros.core.kinematics import tip_position
        for seed in range(1000 + n, 1100 + n):
            data = feasible_instance(n, seed=seed)
            start_tip = tip_position(data["robot"]["link_lengths"], np.array(data["start"]))
            if np.linalg.norm(start_tip - data["goal"]) > 2.0:   # the goal far from the start's tip
                break
        data["name"] = path.stem
        path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))
    return path


def scenes() -> dict[str, Path]:
    found = {name: SHARED / "scenarios" / f"{name}.yaml" for name in ("paper_3r", "paper_5r", "slot_wide_5r",
                                                                      "out_of_reach_3r", "caged_base_5r")}
    for name in ("ompl_corridor_10", "ompl_constricted_10", "ompl_horn_10"):
        found[name] = ROOT / "test" / "benchmarks" / "scenes" / f"{name}.yaml"
    found["limits_long_way_3r"] = SHARED / "targets" / "limits_long_way_3r.yaml"
    for n in EASY_SIZES:
        found[f"easy_{n}r"] = easy_scene(n)
    return found


def length(positions: np.ndarray) -> float:
    return float(np.abs(np.diff(positions, axis=0)).max(axis=1).sum())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("names", nargs="*")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--budget", type=float, default=2.0)
    args = parser.parse_args()
    for name, path in scenes().items():
        if args.names and name not in args.names:
            continue
        scenario = load_scenario(path)
        totals, answers, lengths = [], [], []
        for _ in range(args.runs):
            result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=args.budget)
            totals.append(1000 * result.stats["time_s"]["total"])
            answers.append(result.status.value)
            if result.trajectory is not None:
                lengths.append(length(result.trajectory.positions))
        warm = FibrationPlanner(scenario.scene)
        warm.plan(scenario.query, time_budget=args.budget)
        warm_ms = 1000 * warm.plan(scenario.query, time_budget=args.budget).stats["time_s"]["total"]
        print(f"{name:22s} {'/'.join(sorted(set(answers))):10s} cold median {statistics.median(totals):8.1f} ms "
              f"(min {min(totals):7.1f})  warm {warm_ms:7.1f} ms  length "
              f"{statistics.median(lengths) if lengths else float('nan'):6.2f} rad", flush=True)


if __name__ == "__main__":
    main()
