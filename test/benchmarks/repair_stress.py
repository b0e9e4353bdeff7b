"""In-process stress of the replan after a cutting obstacle, without DDS.

On config/paper_5r.yaml's scene and resolution, one planner plans once, then, as the node's
planning process does for each automatic replan, takes a square dropped across the current
path (centred on a random point of a random link, the tip or an inner one, at a random time of
the path; a few sizes), updates its obstacles with the stages deferred and calls ``replan``
with the path and the obstacles it was planned among. Each replan's wall time, its repair
outcome and the independent checker's verdict are recorded; a replan that gives no feasible
answer counts only where a detour exists (a fresh planner with a long budget finds one). After
each answer the stages catch up on the new obstacles, as the node's markers job makes them, the
square is removed again and the new trajectory becomes the path the next square cuts (back to
the first plan every --reset cases, so paths do not drift far from the node's).

Cases slower than --slow s (the 0.3 s target less the node's 20-30 ms of DDS and re-check) or
that fell back to the full plan are saved under --save (scene, previous path, the obstacles it
was planned among) and can be replayed one by one with --replay.

    PYTHONPATH=$PWD .venv/bin/python test/benchmarks/repair_stress.py [--cases 200] [--seed 0]
        [--reset 10] [--slow 0.27] [--save /tmp/repair_stress] [--replay FILE ...]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import pickle
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import shapely

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from oracles.independent_checker import check_trajectory  # noqa: E402

from fibration_ros.core.kinematics import joint_positions  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402
from fibration_ros.core.result import Status  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Query, Scene, polygon_obstacle  # noqa: E402

# the node's settings in config/paper_5r.yaml (planning_timeout is the replan's budget)
RESOLUTION = Resolution(base_grid=256, lattice_cell=0.04, fiber_samples=64, search_step=0.05)
BUDGET = 5.0
HALVES = (0.03, 0.05, 0.08, 0.12)   # the squares' half sides (m)
# a detour exists when a fresh planner finds one within this long
ORACLE_BUDGET = 20.0


def square(cx: float, cy: float, half: float):
    return [(cx - half, cy - half), (cx + half, cy - half), (cx + half, cy + half),
            (cx - half, cy + half)]


def cutting_square(rng, scene: Scene, query: Query, path: np.ndarray):
    """A square on a random link of the path at a random time that blocks it, clear of the arm
    at the start and of the goal (so the query itself stays possible), or None."""
    lengths = scene.arm.link_lengths
    arm_at_start = shapely.LineString(joint_positions(lengths, np.array(query.start)))
    for _ in range(50):
        q = path[rng.integers(len(path) // 10, 9 * len(path) // 10)]
        joints = joint_positions(lengths, q)
        link = rng.integers(2, len(lengths) + 1)   # links 2..n: link 1 sweeps round the base
        point = joints[link - 1] + rng.uniform(0.3, 1.0) * (joints[link] - joints[link - 1])
        half = float(rng.choice(HALVES))
        box = square(float(point[0]), float(point[1]), half)
        shape = shapely.Polygon(box)
        if shape.distance(arm_at_start) < 0.1 or shape.distance(shapely.Point(query.goal)) < 0.3:
            continue
        cut = polygon_obstacle(box, name="cutting")
        if not check_trajectory(Scene(scene.arm, scene.obstacles + (cut,)), query, path).ok:
            return cut
    return None


def replan(planner: FibrationPlanner, scene: Scene, query: Query, path, planned_among):
    """What the node's planning process does for an automatic replan; (result, seconds)."""
    began = time.perf_counter()
    planner.update_obstacles(scene.obstacles, defer_stages=True)
    result = planner.replan(query, path, BUDGET, previous_obstacles=planned_among)
    return result, time.perf_counter() - began


def percentile(values, p: float) -> float:
    return float(np.percentile(values, p)) if values else float("nan")


def run(options) -> int:
    scenario = load_scenario(REPO / "config" / "paper_5r_scenario.yaml")
    base, query = scenario.scene, scenario.query
    rng = np.random.default_rng(options.seed)
    planner = FibrationPlanner(base, RESOLUTION)
    first = planner.plan(query, BUDGET)
    assert first.status is Status.FEASIBLE, first.message
    planner.stage_workspaces(query.start)
    save = Path(options.save)
    save.mkdir(parents=True, exist_ok=True)
    path = first.trajectory.positions
    times, outcomes, rejected, no_detour, failed = [], Counter(), 0, 0, []
    for case in range(options.cases):
        if case % options.reset == 0:
            path = first.trajectory.positions
        cut = cutting_square(rng, base, query, path)
        if cut is None:
            outcomes["no cutting place on the path"] += 1
            continue
        scene = Scene(base.arm, base.obstacles + (cut,))
        result, seconds = replan(planner, scene, query, path, base.obstacles)
        outcome = result.stats.get("repair", {}).get("outcome", "?")
        feasible = result.status is Status.FEASIBLE
        if not feasible and FibrationPlanner(scene, RESOLUTION).plan(
                query, ORACLE_BUDGET).status is not Status.FEASIBLE:
            no_detour += 1
            continue
        fallback = "time_s" in result.stats and "repair" not in result.stats["time_s"]
        times.append(seconds)
        outcomes[outcome if feasible else f"{outcome}; then no answer ({result.status.value})"] += 1
        ok = feasible and check_trajectory(scene, query, result.trajectory.positions).ok
        rejected += feasible and not ok
        if seconds > options.slow or not ok or fallback:
            name = save / f"case_{options.seed}_{case:03d}.pkl"
            with open(name, "wb") as handle:
                pickle.dump({"scene": scene, "query": query, "path": path,
                             "planned_among": base.obstacles, "seconds": seconds,
                             "outcome": outcome}, handle)
            failed.append((case, seconds, outcome, name))
        # the node's markers job builds the stages of the new set; the square goes again
        planner.stage_workspaces(query.start)
        if ok:
            path = result.trajectory.positions
        if options.verbose:
            print(f"case {case}: {seconds * 1000:.0f} ms, {outcome}", flush=True)
    print(f"{len(times)} cutting squares with a detour ({no_detour} without one left out, "
          f"seed {options.seed})")
    if times:
        ms = [t * 1000 for t in times]
        print(f"replan time: median {percentile(ms, 50):.0f} ms, 90th {percentile(ms, 90):.0f} ms, "
              f"99th {percentile(ms, 99):.0f} ms, worst {max(ms):.0f} ms; "
              f"{sum(t > options.slow for t in times)} over {options.slow:g} s")
    print(f"rejected by the independent checker: {rejected}")
    print("outcomes: " + "; ".join(f"{name}: {count}" for name, count in outcomes.most_common()))
    for case, seconds, outcome, name in failed:
        print(f"  saved case {case}: {seconds * 1000:.0f} ms, {outcome} -> {name}")
    return 0


def replay(options) -> int:
    """Each saved case on a planner of the obstacles its path was planned among."""
    for name in options.replay:
        with open(name, "rb") as handle:
            case = pickle.load(handle)
        scene, query = case["scene"], case["query"]
        planner = FibrationPlanner(Scene(scene.arm, case["planned_among"]), RESOLUTION)
        planner.stage_workspaces(query.start)
        result, seconds = replan(planner, scene, query, case["path"], case["planned_among"])
        ok = result.status is Status.FEASIBLE and check_trajectory(
            scene, query, result.trajectory.positions).ok
        print(f"{name}: {seconds * 1000:.0f} ms (saved {case['seconds'] * 1000:.0f} ms), "
              f"{result.stats.get('repair', {})}, {result.status.value}, checker ok: {ok}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reset", type=int, default=10, help="back to the first plan every this many")
    parser.add_argument("--slow", type=float, default=0.27, help="s: a case slower than this is saved")
    parser.add_argument("--save", default="/tmp/repair_stress")
    parser.add_argument("--replay", nargs="*", help="saved cases to run again")
    parser.add_argument("--verbose", action="store_true")
    options = parser.parse_args()
    return replay(options) if options.replay else run(options)


if __name__ == "__main__":
    sys.exit(main())
