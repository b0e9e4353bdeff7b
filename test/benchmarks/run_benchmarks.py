"""Benchmark suite: our planner (cold, warm) vs OMPL (RRTConnect, RRT) vs a full T^n grid BFS.

    /work/venv/bin/python test/benchmarks/run_benchmarks.py        # writes docs/benchmarks.md

Every answer is judged the same way: a trajectory from any planner counts only if the independent
checker (test/independent_checker.py) accepts it; an infeasible answer from our planner counts
only on a scene whose `expect` is infeasible (each scene's answer is true by construction or is
the shared scenario's proved one). Times are wall-clock in this process, medians over runs.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path[:0] = [str(HERE), str(HERE.parent), str(ROOT)]

import grid_baseline  # noqa: E402
import ompl_peer  # noqa: E402
import scenes  # noqa: E402
from independent_checker import check_trajectory, joint_positions  # noqa: E402

from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402
from fibration_ros.scene import load_scenario  # noqa: E402

SHARED = ROOT.parent / "shared" / "scenarios"
GRID_N = Resolution().fiber_samples  # the planner's angular resolution on every fiber


def path_lengths(lengths, positions):
    """Joint-space length (sum of Euclidean steps) and tip path length (densely interpolated)."""
    steps = np.diff(positions, axis=0)
    joint = float(np.linalg.norm(steps, axis=1).sum())
    t = np.linspace(0, 1, 10, endpoint=False)
    dense = (positions[:-1, None, :] + t[None, :, None] * steps[:, None, :]).reshape(-1, positions.shape[1])
    dense = np.vstack([dense, positions[-1:]])
    tips = joint_positions(lengths, dense)[:, -1]
    return joint, float(np.linalg.norm(np.diff(tips, axis=0), axis=1).sum())


def judged(scenario, positions, claimed: str) -> dict:
    """The outcome after the independent checker: a trajectory must pass to count as feasible."""
    entry = {"outcome": claimed}
    if positions is not None:
        report = check_trajectory(scenario.scene, scenario.query, positions)
        if not report.ok:
            return {"outcome": "rejected", "detail": report.detail}
        entry["joint_length"], entry["tip_length"] = path_lengths(scenario.scene.arm.link_lengths, positions)
    return entry


def run_ours(scenario, runs: int, budget: float) -> dict:
    cold, warm = [], []
    for _ in range(runs):
        began = time.perf_counter()
        planner = FibrationPlanner(scenario.scene)
        result = planner.plan(scenario.query, time_budget=budget)
        cold.append(time.perf_counter() - began)
        checks = result.stats.get("collision_checks", 0)
        for _ in range(runs):
            began = time.perf_counter()
            planner.plan(scenario.query, time_budget=budget)
            warm.append(time.perf_counter() - began)
    positions = result.trajectory.positions if result.trajectory is not None else None
    entry = judged(scenario, positions, result.status.value)
    if entry["outcome"] == "infeasible" and scenario.expect != "infeasible":
        entry = {"outcome": "wrong", "detail": "infeasible claimed on a feasible scene"}
    entry.update(cold=cold, warm=warm, link_checks=checks)
    if result.certificate is not None:
        entry.update(stage=result.certificate.stage, reason=result.certificate.reason.value)
    elif result.status.value == "unknown":
        entry["reason"] = result.reason.value if result.reason else ""
    return entry


def run_ompl(scenario, planner: str, runs: int, limit: float, seed0: int) -> dict:
    times, checks, outcomes, lengths = [], [], [], []
    for run in range(runs):
        peer = ompl_peer.plan(scenario.scene, scenario.query, planner, limit, seed0 + run)
        entry = judged(scenario, peer.positions, peer.outcome)
        times.append(peer.time_s)
        checks.append(peer.link_checks)
        outcomes.append(entry["outcome"])
        if "joint_length" in entry:
            lengths.append((entry["joint_length"], entry["tip_length"]))
    solved = outcomes.count("feasible")
    summary = {"outcome": f"{solved}/{runs} feasible" if solved else
               ("timeout" if "timeout" in outcomes else outcomes[0]),
               "solved": solved, "runs": runs, "times": times, "link_checks": checks,
               "outcomes": outcomes}
    if lengths:
        summary["joint_length"] = statistics.median(v[0] for v in lengths)
        summary["tip_length"] = statistics.median(v[1] for v in lengths)
    return summary


def run_grid(scenario) -> dict:
    grid = grid_baseline.plan(scenario.scene, scenario.query, GRID_N)
    entry = judged(scenario, grid.positions, grid.outcome)
    entry.update(times=[grid.time_s], link_checks=grid.link_checks, cells=grid.cells, detail=grid.detail)
    return entry


def machine() -> str:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor())
    memory = next((line.split()[1] for line in Path("/proc/meminfo").read_text().splitlines()
                   if line.startswith("MemTotal")), "?")
    import ompl
    import shapely
    try:
        ompl_version = subprocess.run([sys.executable, "-m", "pip", "show", "ompl"], capture_output=True,
                                      text=True).stdout.split("Version:")[1].split()[0]
    except (IndexError, OSError):
        ompl_version = getattr(ompl, "__version__", "?")
    return (f"{cpu}, {os.cpu_count()} cores, {int(memory) // 1024} MiB RAM; Python "
            f"{platform.python_version()}, numpy {np.__version__}, shapely {shapely.__version__}, "
            f"ompl {ompl_version} (PyPI); {platform.platform()}")


def fmt_times(times) -> str:
    if not times:
        return ""
    return f"{statistics.median(times):.3f} ({min(times):.3f}-{max(times):.3f})"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="docs directory to write")
    parser.add_argument("--runs", type=int, default=3, help="runs per planner on feasible scenes")
    parser.add_argument("--ompl-time", type=float, default=4.0, help="OMPL time limit per run (s)")
    parser.add_argument("--budget", type=float, default=None,
                        help="our planner's time budget (s); default: the OMPL time limit, so both get the same")
    parser.add_argument("--only", nargs="*", help="scenario names to run (default: all)")
    args = parser.parse_args(argv)
    if args.budget is None:
        args.budget = args.ompl_time
    began = time.perf_counter()
    ompl_peer.ou.RNG.setSeed(12345)  # OMPL's global seed: the runs differ, the sequence repeats

    files = sorted(SHARED.glob("*.yaml")) + scenes.generate()
    scenarios = [load_scenario(f) for f in files]
    if args.only:
        scenarios = [s for s in scenarios if s.name in args.only]
    rows = []
    for scenario in scenarios:
        n = scenario.scene.arm.n
        # A timeout is a timeout: on scenes infeasible by construction one OMPL run each shows it.
        runs = 1 if scenario.expect == "infeasible" else args.runs
        row = {"name": scenario.name, "n": n, "expect": scenario.expect or "", "source": str(scenario.source)}
        row["ours"] = run_ours(scenario, args.runs, args.budget)
        for planner in ompl_peer.PLANNERS:
            row[planner] = run_ompl(scenario, planner, runs, args.ompl_time, 1000 * len(rows))
        row["grid"] = run_grid(scenario) if n <= 4 else {
            "outcome": "not run", "cells": GRID_N ** n, "link_checks_needed": n * GRID_N ** n}
        rows.append(row)
        print(f"{scenario.name:26s} n={n:2d} ours {row['ours']['outcome']:10s} "
              f"cold {fmt_times(row['ours']['cold'])}  RRTConnect {row['RRTConnect']['outcome']} "
              f"{fmt_times(row['RRTConnect']['times'])}  grid {row['grid']['outcome']}", flush=True)
    elapsed = time.perf_counter() - began
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmarks.json").write_text(json.dumps(
        {"machine": machine(), "seconds": elapsed, "args": {k: str(v) for k, v in vars(args).items()},
         "rows": rows}, indent=1))
    import report
    report.write(args.out, rows, machine(), elapsed, args)
    from fibration_ros import plotting  # the paper's figures from the shared scenes, same run
    plotting.main([str(args.out / "figures"), *map(str, sorted(SHARED.glob("*.yaml")))])
    print(f"wrote {args.out / 'benchmarks.md'} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    # OMPL's nanobind module reports "leaked" objects at interpreter exit; skip that noise.
    os._exit(code)
