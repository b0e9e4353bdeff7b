"""Benchmark suite: our planner (cold, warm) vs OMPL RRTConnect at its best, side by side in one run.

    .venv/bin/python test/benchmarks/run_benchmarks.py           # full run, writes docs/ and README
    .venv/bin/python test/benchmarks/run_benchmarks.py --quick   # smoke run, writes /tmp only

Every answer is judged the same way: a trajectory from any planner counts only if the independent
checker (test/oracles/independent_checker.py) accepts it; an "infeasible" counts as correct only on a scene
whose `expect` is infeasible (true by construction, or proved: see each scene's description or
proof), as wrong on a feasible one, and as unverified on an unlabelled one. Times are wall-clock
in this process. Peak memory is measured in a fresh subprocess per run.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from benchmarks import grid_baseline  # noqa: E402
from benchmarks import scenes  # noqa: E402
from oracles.independent_checker import check_interpolated, check_trajectory, interpolation_extremes  # noqa: E402

from fibration_ros.planner import FibrationPlanner, Resolution, forget_shared_caches  # noqa: E402
from fibration_ros.core.result import Trajectory  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402

SHARED = ROOT.parent / "shared"
GRID_N = Resolution().fiber_samples  # the planner's angular resolution on every fiber
VELOCITY, ACCELERATION = 1.0, 2.0    # rad/s, rad/s^2 for every joint: the timing every path gets
MANY_LINKS = 20  # above this, one run per planner (see main)
MEMORY_SCENES = ("family_05r_feasible", "family_20r_feasible", "family_100r_feasible")
QUICK_SCENES = ("paper_3r", "paper_5r", "caged_base_5r", "family_05r_feasible",
                "trapped_05r_feasible", "cluttered_03r_702")
CLASSES = (("family_", "seeded family n = 3..100"), ("trapped_", "trapped arms"),
           ("caged_", "caged last links"), ("cluttered_", "cluttered 3R/4R"),
           ("ompl_", "OMPL's own problems"))


def scene_class(scenario) -> str:
    source = str(scenario.source)
    if "/shared/scenarios/" in source:
        return "shared scenarios"
    if "/shared/targets/" in source:
        return "shared targets"
    return next((label for prefix, label in CLASSES if scenario.name.startswith(prefix)), "other")


def quality(scenario, positions, trajectory=None) -> dict:
    """Checker verdict and path quality: length (sum of the largest joint change per step, i.e. the
    duration at 1 rad/s), duration after the project's timing of the path (stopping at every
    corner: the same timing for every planner's path), minimum sampled clearance. ``trajectory``:
    a planner's published motion (ours): its points as a polyline and the cubic and quintic
    interpolation between them are judged too, and its own duration kept ("motion")."""
    report = check_trajectory(scenario.scene, scenario.query, positions)
    if not report.ok:
        return {"accepted": False, "detail": report.detail}
    arm = scenario.scene.arm
    # the checker knows no joint limits; the limit box is convex, so checking the points suffices
    outside = np.flatnonzero(((positions < arm.lower) | (positions > arm.upper)).any(axis=0))
    if len(outside):
        return {"accepted": False, "detail": f"joints {[arm.joint_names[i] for i in outside]} leave their limits"}
    steps = np.abs(np.diff(positions, axis=0))
    timed = Trajectory.timed(scenario.scene.arm.joint_names, positions, VELOCITY, ACCELERATION)
    entry = {"accepted": True, "length": float(steps.max(axis=1).sum()) if len(steps) else 0.0,
             "duration": float(timed.time_from_start[-1]), "clearance": float(report.min_clearance)}
    if trajectory is not None:
        entry.update(executed(scenario, trajectory))
    return entry


def executed(scenario, trajectory) -> dict:
    """The independent checker on what a controller executes: the published points as a
    polyline, the cubic and quintic interpolation between them, and the joint limits between
    the points (the interpolation's extremes)."""
    t, q, v, a = trajectory.time_from_start, trajectory.positions, trajectory.velocities, trajectory.accelerations
    scene, query, arm = scenario.scene, scenario.query, scenario.scene.arm
    for report in (check_trajectory(scene, query, q), check_interpolated(scene, query, t, q, v, a)):
        if not report.ok:
            return {"accepted": False, "detail": report.detail}
    extremes = interpolation_extremes(t, q, v, a)
    if np.any(extremes["lowest"] < arm.lower - 1e-12) or np.any(extremes["highest"] > arm.upper + 1e-12):
        return {"accepted": False, "detail": "the interpolation leaves the joint limits between points"}
    return {"motion": float(t[-1]), "points": len(t), "corners": trajectory.corners}


def verdict(expect: str | None, outcome: str) -> str:
    if outcome == "feasible":  # already accepted by the checker
        return "contradicts label" if expect == "infeasible" else "correct"
    if outcome == "infeasible":
        return {"infeasible": "correct", "feasible": "wrong"}.get(expect, "unverified")
    if outcome == "rejected":
        return "wrong"
    return "unanswered"


def split(result) -> dict:
    """Where a cold feasible answer's time went (s): until the search's first raw path, the
    polish (alternatives, retargets, shortcuts), densifying and verification, the rest (timing,
    the result)."""
    times = result.stats.get("time_s", {})
    if "first_path" not in times:
        return {}
    parts = {"first_path": times["first_path"], "goal_draws": result.stats.get("search", {}).get("time_s", {}).get(
        "goals", 0.0), "stages": times.get("stages", 0.0) + times.get("base_occupancy", 0.0),
        "polish": times.get("shortcut", 0.0), "verify": times.get("lift", 0.0) + times.get("verify", 0.0)}
    parts["rest"] = max(0.0, times["total"] - parts["first_path"] - parts["polish"] - parts["verify"])
    return parts


def run_ours(scenario, runs: int, budget: float) -> dict:
    cold, warm, splits = [], [], []
    for _ in range(runs):
        forget_shared_caches()   # cold: nothing of an earlier run's scene is reused
        began = time.perf_counter()
        planner = FibrationPlanner(scenario.scene)
        result = planner.plan(scenario.query, time_budget=budget, max_joint_velocity=VELOCITY,
                              max_joint_acceleration=ACCELERATION)
        cold.append(time.perf_counter() - began)
        splits.append(split(result))
        if result.status.value == "unknown":
            break  # an unknown spent the whole budget; repeating it (or a warm query) repeats that
        began = time.perf_counter()
        planner.plan(scenario.query, time_budget=budget, max_joint_velocity=VELOCITY,
                     max_joint_acceleration=ACCELERATION)
        warm.append(time.perf_counter() - began)
    entry = {"outcome": result.status.value, "cold": cold, "warm": warm,
             "link_checks": result.stats.get("collision_checks", 0)}
    if all(splits):
        entry["split"] = {key: statistics.median(s[key] for s in splits) for key in splits[0]}
    if result.trajectory is not None:
        entry["quality"] = quality(scenario, result.trajectory.path, result.trajectory)
        if not entry["quality"]["accepted"]:
            entry["outcome"] = "rejected"
    if result.certificate is not None:
        entry.update(stage=result.certificate.stage, reason=result.certificate.reason.value)
    elif result.status.value == "unknown":
        entry["reason"] = result.reason.value if result.reason else ""
    entry["verdict"] = verdict(scenario.expect, entry["outcome"])
    return entry


def run_ompl(scenario, planner: str, runs: int, limit: float, seed0: int) -> dict:
    from benchmarks import ompl_peer
    summary = {"runs": runs, "times": [], "simplify": [], "states": [], "outcomes": [],
               "first": [], "simplified": []}
    for run in range(runs):
        peer = ompl_peer.plan(scenario.scene, scenario.query, planner, limit, seed0 + run)
        outcome = peer.outcome
        if peer.positions is not None:
            first, simplified = quality(scenario, peer.positions), quality(scenario, peer.simplified)
            summary["first"].append(first)
            summary["simplified"].append(simplified)
            outcome = "feasible" if first["accepted"] and simplified["accepted"] else "rejected"
        summary["times"].append(peer.time_s)
        summary["simplify"].append(peer.simplify_s)
        summary["states"].append(peer.states_checked)
        summary["outcomes"].append(outcome)
        if outcome == "not_run":
            summary["detail"] = peer.detail
            break
        if outcome in ("timeout", "gave_up") and scenario.expect != "feasible":
            break  # where no path is known to exist, one run to the limit says what more would
    outcomes = summary["outcomes"]
    summary["solved"] = outcomes.count("feasible")
    summary["runs"] = len(outcomes)
    summary["outcome"] = (f"{summary['solved']}/{len(outcomes)} feasible" if summary["solved"] else
                          "rejected" if "rejected" in outcomes else outcomes[0])
    summary["verdict"] = ("wrong" if "rejected" in outcomes else
                          verdict(scenario.expect, "feasible") if summary["solved"] else "unanswered")
    return summary


def run_grid(scenario) -> dict:
    grid = grid_baseline.plan(scenario.scene, scenario.query, GRID_N)
    entry = {"outcome": grid.outcome, "times": [grid.time_s], "link_checks": grid.link_checks,
             "cells": grid.cells, "detail": grid.detail}
    if grid.positions is not None:
        entry["quality"] = quality(scenario, grid.positions)
        if not entry["quality"]["accepted"]:
            entry["outcome"] = "rejected"
    return entry


def peak_resident_mib() -> float:
    # VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the parent across fork and exec
    status = Path("/proc/self/status").read_text()
    return int(status.split("VmHWM:")[1].split()[0]) / 1024


def memory_probe(path: str, planner: str, budget: float) -> dict:
    """Run in a fresh interpreter: one planning run and this process's peak resident memory."""
    scenario = load_scenario(path)
    if planner != "ours":
        from benchmarks import ompl_peer
        ompl_peer.warm_up()
    before = peak_resident_mib()
    began = time.perf_counter()
    if planner == "ours":
        outcome = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget).status.value
    else:
        outcome = ompl_peer.plan(scenario.scene, scenario.query, planner, budget, 0).outcome
    return {"scene": scenario.name, "n": scenario.scene.arm.n, "planner": planner, "outcome": outcome,
            "seconds": time.perf_counter() - began, "before_mib": before,
            "peak_mib": peak_resident_mib()}


def measure_memory(names, planners, budget: float) -> list[dict]:
    rows = []
    for name in names:
        path = scenes.SCENE_DIR / f"{name}.yaml"
        for planner in planners:
            done = subprocess.run([sys.executable, __file__, "--memory-probe", str(path), planner,
                                   "--budget", str(budget)], capture_output=True, text=True, timeout=600)
            line = next((x for x in done.stdout.splitlines() if x.startswith("{")), None)
            rows.append(json.loads(line) if line else {"scene": name, "planner": planner,
                                                       "error": done.stderr.strip()[-300:]})
            print(f"memory {name} {planner}: {rows[-1].get('peak_mib', '?')} MiB", flush=True)
    return rows


def machine() -> str:
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor())
    memory = next((line.split()[1] for line in Path("/proc/meminfo").read_text().splitlines()
                   if line.startswith("MemTotal")), "?")
    from importlib.metadata import version
    return (f"{cpu}, {os.cpu_count()} cores, {int(memory) // 1024} MiB RAM, load average "
            f"{os.getloadavg()[0]:.1f} at the end; Python {platform.python_version()}, numpy "
            f"{version('numpy')}, shapely {version('shapely')}, ompl {version('ompl')} and numba "
            f"{version('numba')} (PyPI); {platform.platform()}")


def _median(values) -> str:
    return f"{statistics.median(values):.3f}" if values else "-"


def _readme(args) -> Path | None:
    # the README's headline follows only the committed docs/, never a smoke or scratch run
    writes_docs = not args.quick and args.out.resolve() == (ROOT / "docs").resolve()
    return ROOT / "README.md" if writes_docs else None


def scenario_files(quick: bool) -> list[Path]:
    names = QUICK_SCENES if quick else None
    shared = sorted((SHARED / "scenarios").glob("*.yaml")) + sorted((SHARED / "targets").glob("*.yaml"))
    if quick:
        shared = [f for f in shared if f.stem in names]
    return shared + scenes.generate(names=names if quick else None)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None,
                        help="directory to write (default: docs/, or a temporary one with --quick)")
    parser.add_argument("--runs", type=int, default=3, help="runs per planner on scenes not known infeasible")
    parser.add_argument("--ompl-time", type=float, default=4.0, help="OMPL time limit per run (s)")
    parser.add_argument("--budget", type=float, default=None,
                        help="our planner's time budget (s); default: the OMPL time limit, so both get the same")
    parser.add_argument("--planners", nargs="+", default=["RRTConnect"], help="OMPL planners (RRTConnect, RRT)")
    parser.add_argument("--only", nargs="*", help="scenario names to run (default: all)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {len(QUICK_SCENES)} scenes, 1 run, 1 s limit, memory at 5R only, "
                             "no figures, writes to a temporary directory unless --out is given")
    parser.add_argument("--report", type=Path, metavar="JSON",
                        help="only rewrite benchmarks.md (and, for docs/, the README headline) from a saved "
                             "benchmarks.json of the same options, without planning")
    parser.add_argument("--memory-probe", nargs=2, metavar=("SCENE", "PLANNER"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.quick:
        args.runs, args.ompl_time = 1, min(args.ompl_time, 1.0)
    if args.budget is None:
        args.budget = args.ompl_time
    if args.memory_probe:
        print(json.dumps(memory_probe(*args.memory_probe, args.budget)))
        return 0
    if args.out is None:
        args.out = Path(tempfile.mkdtemp(prefix="fibration_bench_")) if args.quick else ROOT / "docs"
    if args.report:
        from benchmarks import report
        report.write(args.out, json.loads(args.report.read_text()), args, readme=_readme(args))
        return 0
    began = time.perf_counter()
    from benchmarks import ompl_peer
    compile_s = ompl_peer.warm_up()
    ompl_peer.ou.RNG.setSeed(12345)  # OMPL's global seed: the runs differ, the sequence repeats

    scenarios = [load_scenario(f) for f in scenario_files(args.quick)]
    if args.only:
        scenarios = [s for s in scenarios if s.name in args.only]
    rows = []
    for scenario in scenarios:
        n = scenario.scene.arm.n
        # A timeout is a timeout: on scenes known infeasible one OMPL run each shows it. Long arms
        # get one run each: the independent checker needs tens of seconds for one 100-link path.
        runs = 1 if scenario.expect == "infeasible" or n > MANY_LINKS else args.runs
        row = {"name": scenario.name, "n": n, "class": scene_class(scenario), "expect": scenario.expect or "",
               "source": str(scenario.source)}
        row["ours"] = run_ours(scenario, 1 if n > MANY_LINKS else args.runs, args.budget)
        for planner in args.planners:
            row[planner] = run_ompl(scenario, planner, runs, args.ompl_time, 1000 * len(rows))
        # the grid BFS only where it is cheap (n = 3: 0.1 s; 4R costs 10-20 s a scene), and for
        # point goals (it searches for a cell whose tip lies near the goal point)
        cheap = n <= 3 and scenario.query.kind == "point"
        row["grid"] = run_grid(scenario) if cheap else {"outcome": "not run", "cells": GRID_N ** n}
        rows.append(row)
        peer = row[args.planners[0]]
        print(f"{scenario.name:26s} n={n:3d} {row['expect'] or '?':10s} ours {row['ours']['outcome']:10s} "
              f"cold {_median(row['ours']['cold'])}  {args.planners[0]} {peer['outcome']} "
              f"{_median(peer['times'])} +simplify {_median(peer['simplify'])}", flush=True)
    memory = measure_memory(MEMORY_SCENES[:1] if args.quick else MEMORY_SCENES,
                            ["ours", args.planners[0]], args.budget)
    elapsed = time.perf_counter() - began
    args.out.mkdir(parents=True, exist_ok=True)
    run = {"machine": machine(), "seconds": elapsed, "numba_load_s": compile_s, "quick": args.quick,
           "grid_n": GRID_N, "timing": [VELOCITY, ACCELERATION],
           "args": {k: str(v) for k, v in vars(args).items()}, "rows": rows, "memory": memory}
    (args.out / "benchmarks.json").write_text(json.dumps(run, indent=1))
    from benchmarks import report
    report.write(args.out, run, args, readme=_readme(args))
    if not args.quick:
        from fibration_ros.tools import plotting  # the paper's figures from the shared scenes, same run
        plotting.main([str(args.out / "figures"), *map(str, sorted((SHARED / "scenarios").glob("*.yaml")))])
    print(f"wrote {args.out / 'benchmarks.md'} in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    # OMPL's nanobind module reports "leaked" objects at interpreter exit; skip that noise.
    os._exit(code)
