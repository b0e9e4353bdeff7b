"""Pose and joint goals against OMPL RRTConnect, beside the point goals, in one run.

For each scene: its point goal, then the tip pose and the joint configuration that our point
answer ended in (so every goal is reachable), each planned cold by a fresh FibrationPlanner and
by the OMPL peer (ompl_peer.py: a pose goal region sampled by IK, a joint goal state) with the
same time limit. Every path from either is checked here from the angles alone: the independent
clearance (test/oracles/independent_checker.py) on the densified points and the goal's tolerances.
Prints one line per scene and kind: ours (status, ms, path length in rad) | OMPL's (outcome,
first-solution ms, simplified length).

    .venv/bin/python test/benchmarks/goal_kinds.py [--time-limit 4] [--repeats 3]
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.densify import densify  # noqa: E402
from fibration_ros.core.kinematics import tip_position  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402
from fibration_ros.planner import FibrationPlanner, forget_shared_caches  # noqa: E402
from oracles.independent_checker import Clearance  # noqa: E402
from benchmarks import ompl_peer  # noqa: E402

REPO = HERE.parents[1]
SCENES = ["test/benchmarks/scenes_search/easy_005r.yaml", "test/benchmarks/scenes_search/easy_020r.yaml",
          "test/benchmarks/scenes_search/easy_050r.yaml", "config/paper_3r_scenario.yaml", "config/paper_5r_scenario.yaml"]


def reached(scene, query, q) -> bool:
    if query.kind == "joints":
        return bool(np.abs((q - np.asarray(query.goal_joints) + math.pi) % (2 * math.pi) - math.pi).max()
                    <= query.goal_joint_tolerance)
    lengths = np.asarray(scene.arm.link_lengths)
    phi = np.cumsum(q)
    tip = np.array([(lengths * np.cos(phi)).sum(), (lengths * np.sin(phi)).sum()])
    ok = np.linalg.norm(tip - np.asarray(query.goal)) <= query.goal_tolerance
    if query.kind == "pose":
        ok &= abs((phi[-1] - query.goal_theta + math.pi) % (2 * math.pi) - math.pi) <= query.goal_orientation_tolerance
    return bool(ok)


def accepted(scene, query, positions) -> bool:
    if positions is None:
        return False
    dense = densify(list(positions), 0.005)
    return reached(scene, query, dense[-1]) and bool((Clearance(scene).of(dense) > 0).all())


def length(positions) -> float:
    return float(np.abs(np.diff(positions, axis=0)).max(axis=1).sum()) if positions is not None else math.nan


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--time-limit", type=float, default=4.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    ompl_peer.warm_up()
    FibrationPlanner(load_scenario(REPO / SCENES[0]).scene).plan(load_scenario(REPO / SCENES[0]).query)
    print(f"time limit {args.time_limit:g} s, median of {args.repeats}; {ompl_peer.CONFIGURATION.format(planner='RRTConnect')}")
    for path in SCENES:
        scenario = load_scenario(REPO / path)
        scene = scenario.scene
        first = FibrationPlanner(scene).plan(scenario.query, time_budget=args.time_limit)
        if first.trajectory is None:
            print(f"{Path(path).stem}: the point goal was not answered feasible; skipped")
            continue
        end = first.trajectory.positions[-1]
        tip = tip_position(scene.arm.link_lengths, end)
        theta = float((np.sum(end) + math.pi) % (2 * math.pi) - math.pi)
        queries = {"point": scenario.query,
                   "pose": Query.pose(scenario.query.start, float(tip[0]), float(tip[1]), theta,
                                      scenario.query.goal_tolerance, 0.02),
                   "joints": Query.joints(scenario.query.start, tuple(float(v) for v in end), 0.01)}
        for kind, query in queries.items():
            ours, peer = [], []
            for repeat in range(args.repeats):
                forget_shared_caches()
                began = time.perf_counter()
                result = FibrationPlanner(scene).plan(query, time_budget=args.time_limit)
                seconds = time.perf_counter() - began
                positions = result.trajectory.positions if result.trajectory is not None else None
                ours.append((result.status.value if result.status.value != "feasible" or accepted(scene, query, positions)
                             else "rejected", seconds, length(positions)))
                run = ompl_peer.plan(scene, query, "RRTConnect", args.time_limit, seed=repeat)
                outcome = run.outcome
                if outcome == "feasible" and not accepted(scene, query, run.simplified):
                    outcome = "rejected"
                peer.append((outcome, run.time_s, length(run.simplified)))

            def summary(runs):
                statuses = "/".join(sorted({r[0] for r in runs}))
                return (f"{statuses} {statistics.median(r[1] for r in runs) * 1e3:.0f} ms, "
                        f"length {statistics.median(r[2] for r in runs):.2f} rad")
            print(f"{Path(path).stem:18s} {kind:6s} ours {summary(ours)} | OMPL {summary(peer)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
