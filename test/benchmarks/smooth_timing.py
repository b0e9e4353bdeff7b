"""Blended corners against stopping at every corner, on every benchmark scene with an answer.

    .venv/bin/python test/benchmarks/smooth_timing.py            # every scene, a Markdown table
    .venv/bin/python test/benchmarks/smooth_timing.py --only paper_5r slot_wide_5r

Per feasible answer (1 rad/s and 2 rad/s^2 per joint, as run_benchmarks times every path): the
published duration; the duration of the time-optimal motion that stops at every corner of the
same verified path (the closed-form bang-bang timing per straight piece that the planner used
before its corners were blended); corners passed without stopping; points published; the time
the timing step took (densify, verify and the goal test excluded); and the independent
checker's verdict on the published points as a polyline and on the cubic and quintic
interpolation between them. With --jerk J the same with a jerk limit of J rad/s^3 per joint,
and the peak jerk of the interpolation the checker measures.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from benchmarks.run_benchmarks import ACCELERATION, VELOCITY, scenario_files  # noqa: E402
from oracles.independent_checker import check_interpolated, check_trajectory, interpolation_extremes  # noqa: E402

from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402


def stop_at_corners(path: np.ndarray, velocity: float, acceleration: float) -> float:
    """Seconds of the time-optimal motion along ``path`` (its ends and corners) that rests at
    every corner: per straight piece, bang-bang at the tightest joint's limits."""
    steps = np.diff(path, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    steepest = (np.abs(steps) / lengths[:, None]).max(axis=1)
    top, accel = velocity / steepest, acceleration / steepest
    cruising = lengths >= top ** 2 / accel
    return float(np.where(cruising, lengths / top + top / accel, 2 * np.sqrt(lengths / accel)).sum())


def measure(scenario, jerk: float | None, budget: float) -> dict | None:
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget, max_joint_velocity=VELOCITY,
                                                   max_joint_acceleration=ACCELERATION, max_joint_jerk=jerk)
    trajectory = result.trajectory
    if trajectory is None:
        return None
    t, q, v, a = trajectory.time_from_start, trajectory.positions, trajectory.velocities, trajectory.accelerations
    polyline = check_trajectory(scenario.scene, scenario.query, q)
    interpolated = check_interpolated(scenario.scene, scenario.query, t, q, v, a)
    return {"duration": float(t[-1]), "stops": stop_at_corners(trajectory.path, VELOCITY, ACCELERATION),
            "corners": trajectory.corners, "points": len(t), "timing_s": result.stats["time_s"].get("timing", 0.0),
            "checker": "accepted" if polyline.ok and interpolated.ok else
            f"REJECTED: {polyline.detail if not polyline.ok else interpolated.detail}",
            "peak_jerk": float(interpolation_extremes(t, q, v, a)["jerk"].max())}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="scenario names (default: all)")
    parser.add_argument("--jerk", type=float, default=None, help="jerk limit, rad/s^3 per joint (default: none)")
    parser.add_argument("--budget", type=float, default=4.0, help="planning budget per scene (s)")
    args = parser.parse_args(argv)
    rows, ratios = [], []
    print(f"| scene | n | corners | passed | points | stop at corners (s) | blended (s) | ratio | timing step (ms) "
          f"| peak jerk (rad/s^3) | checker |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for path in scenario_files(False):
        scenario = load_scenario(path)
        if args.only and scenario.name not in args.only:
            continue
        row = measure(scenario, args.jerk, args.budget)
        if row is None:
            continue
        corners = row["corners"]
        ratio = row["duration"] / row["stops"]
        if corners["corners"]:
            ratios.append(ratio)
        rows.append(row)
        print(f"| {scenario.name} | {scenario.scene.arm.n} | {corners['corners']} | {corners['blended']} | "
              f"{row['points']} | {row['stops']:.3f} | {row['duration']:.3f} | {ratio:.3f} | "
              f"{1e3 * row['timing_s']:.0f} | {row['peak_jerk']:.4g} | {row['checker']} |", flush=True)
    straight = [r["duration"] / r["stops"] for r in rows if not r["corners"]["corners"]]
    if ratios:
        print(f"\nscenes that stop at corners today: {len(ratios)}, duration ratio median "
              f"{statistics.median(ratios):.3f}, worst {max(ratios):.3f}; scenes without corners: "
              f"{len(straight)}, worst ratio {max(straight, default=float('nan')):.4f}; every answer "
              f"{'accepted' if all(r['checker'] == 'accepted' for r in rows) else 'NOT accepted'}; "
              f"load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
