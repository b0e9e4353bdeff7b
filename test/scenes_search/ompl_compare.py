"""OMPL RRTConnect plus its path simplification on the measuring scenes (needs `ompl`).

    .venv/bin/python test/scenes_search/ompl_compare.py [--runs 3] [names...]

The peer of test/benchmarks/ompl_peer.py (same validity model, same IK goal sampler), with
``simplifySolution()`` after the solve; prints the median solve and simplify times and the
median length of the simplified path (sum over steps of the largest joint change, after
unwrapping, as measure.py counts ours). Its collision predicate is Python, not the compiled one
issue 10 quotes, so its times here are an upper bound on OMPL's.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "test"))
sys.path.insert(0, str(HERE.parents[1] / "test" / "benchmarks"))
sys.path.insert(0, str(HERE))

from ompl import base as ob  # noqa: E402
from ompl import geometric as og  # noqa: E402

from measure import length, scenes  # noqa: E402
from ompl_peer import MOTION_STEP, CollisionModel, IKGoal, _values  # noqa: E402
from fibration_ros.scene import load_scenario  # noqa: E402


def run(scene, query, time_limit: float, seed: int):
    from ompl import util as ou
    ou.RNG.setSeed(seed + 1)
    n = scene.arm.n
    model = CollisionModel(scene)
    space = ob.CompoundStateSpace()
    for _ in range(n):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    space.lock()
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda state: not model.collides(_values(state, n)))
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(MOTION_STEP / scene.arm.total_length / space.getMaximumExtent())
    start = space.allocState()
    for i, value in enumerate(query.start):
        start[i].value = value
    space.enforceBounds(start)
    setup.setStartState(start)
    setup.setGoal(IKGoal(si, scene.arm.link_lengths, query.goal, query.goal_tolerance, np.random.default_rng(seed)))
    setup.setPlanner(og.RRTConnect(si))
    began = time.perf_counter()
    setup.solve(time_limit)
    solve = time.perf_counter() - began
    if not setup.haveExactSolutionPath():
        return solve, None, None
    began = time.perf_counter()
    setup.simplifySolution()
    simplify = time.perf_counter() - began
    path = setup.getSolutionPath()
    raw = np.array([_values(path.getState(i), n) for i in range(path.getStateCount())])
    return solve, simplify, length(np.unwrap(raw, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("names", nargs="*")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=5.0)
    args = parser.parse_args()
    for name, path in scenes().items():
        if (args.names and name not in args.names) or name == "limits_long_way_3r":
            continue   # OMPL's SO(2) joints know no limits
        scenario = load_scenario(path)
        if scenario.expect != "feasible":
            continue
        runs = [run(scenario.scene, scenario.query, args.time_limit, seed) for seed in range(args.runs)]
        solved = [r for r in runs if r[1] is not None]
        if not solved:
            print(f"{name:22s} OMPL RRTConnect: no path in {args.time_limit} s", flush=True)
            continue
        print(f"{name:22s} OMPL RRTConnect solved {len(solved)}/{len(runs)}: solve median "
              f"{1000 * statistics.median(r[0] for r in solved):8.1f} ms + simplify "
              f"{1000 * statistics.median(r[1] for r in solved):7.1f} ms, simplified length "
              f"{statistics.median(r[2] for r in solved):6.2f} rad", flush=True)


if __name__ == "__main__":
    main()
