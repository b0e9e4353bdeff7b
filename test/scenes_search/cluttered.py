"""Random cluttered 3R scenes: our answer at a 2 s budget, and OMPL RRTConnect (the benchmark
peer, Python checker) on every scene we leave unknown. Issue 9 asks that no scene a sampler
solves stays unknown.

    .venv/bin/python test/scenes_search/cluttered.py [--scenes 12] [--ompl-limit 20]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "test"))
sys.path.insert(0, str(HERE.parents[1] / "test" / "benchmarks"))

from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.scene import Arm, Query, Scene, circle_obstacle  # noqa: E402
from fibration_ros.verify import ArmChecker  # noqa: E402


def scene(seed: int):
    rng = np.random.default_rng(seed)
    arm = Arm((1.0, 0.8, 0.6), link_radius=0.02)
    obstacles = []
    for k in range(14):
        r, a = rng.uniform(0.6, 2.3), rng.uniform(-math.pi, math.pi)
        obstacles.append(circle_obstacle((r * math.cos(a), r * math.sin(a)), rng.uniform(0.08, 0.22), f"c{k}"))
    world = Scene(arm, tuple(obstacles))
    checker = ArmChecker(world)
    while True:
        start = rng.uniform(-math.pi, math.pi, 3)
        if (checker.link_clearances(start) > 0.01).all():
            break
    while True:
        goal = rng.uniform(-math.pi, math.pi, 3)
        if (checker.link_clearances(goal) > 0.01).all():
            break
    tip = np.cumsum(np.array(arm.link_lengths)[:, None] * np.stack([np.cos(np.cumsum(goal)), np.sin(np.cumsum(goal))], 1), 0)[-1]
    return world, Query(tuple(start), tuple(tip), 0.02)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", type=int, default=12)
    parser.add_argument("--ompl-limit", type=float, default=20.0)
    args = parser.parse_args()
    for seed in range(args.scenes):
        world, query = scene(seed)
        result = FibrationPlanner(world).plan(query, time_budget=2.0)
        line = f"seed {seed:2d}: {result.status.value:10s} {1000 * result.stats['time_s']['total']:7.1f} ms"
        if result.status.value == "unknown":
            from ompl_peer import plan as ompl_plan
            peer = ompl_plan(world, query, "RRTConnect", args.ompl_limit, seed)
            line += f"  OMPL RRTConnect: {peer.outcome} after {peer.time_s:.2f} s"
        print(line, flush=True)


if __name__ == "__main__":
    main()
