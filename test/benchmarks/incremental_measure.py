"""Measure incremental obstacle updates: on paper_5r, one small circle moves between two
places far from the path; each round times ``update_obstacles`` + ``plan`` on a warm planner
against a new planner + ``plan``, and prints the medians and worst cases (not a test: timings
depend on the machine's load).

    PYTHONPATH=. .venv/bin/python test/benchmarks/incremental_measure.py [--rounds 10] [--stages] [--cutting]

``--cutting`` moves it between two places on the path instead (each update needs a detour).
``--stages`` also builds every stage before planning (``stage_workspaces``), as the node's
planning process does for each job.
"""
import argparse
import statistics
import time

import numpy as np

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, circle_obstacle

SCENARIO = "config/paper_5r_scenario.yaml"
# far from the path from the start (upper right) to the goal (-2.2, -1.6), inside the reach
PLACES = [(2.6, 2.2), (2.4, 2.5)]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--stages", action="store_true")
    parser.add_argument("--cutting", action="store_true",
                        help="move the circle between two places ON the first path (a detour is needed)")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    static, query = scenario.scene.obstacles, scenario.query
    places, radius = PLACES, 0.1
    if args.cutting:
        # the third joint of the static scene's answer at 40 % and 60 % of its path
        path = FibrationPlanner(scenario.scene).plan(query).trajectory.positions
        lengths = np.asarray(scenario.scene.arm.link_lengths)
        places = [tuple(joint_positions(lengths, path[int(f * (len(path) - 1))][None])[0, 3]) for f in (0.4, 0.6)]
        radius = 0.08

    def obstacles(round_):
        return static + (circle_obstacle(places[round_ % 2], radius, "moving"),)

    parts = {"update": [], "stages": [], "plan": []}
    fresh_parts = {"new planner": [], "stages": [], "plan": []}

    def answer(planner, record):
        began = time.perf_counter()
        if args.stages:
            planner.stage_workspaces(query.start)
        built = time.perf_counter()
        result = planner.plan(query, time_budget=2.0)
        if record is not None:
            record["stages"].append(built - began)
            record["plan"].append(time.perf_counter() - built)
        return result

    warm = FibrationPlanner(Scene(scenario.scene.arm, obstacles(1)))
    answer(warm, None)
    incremental, scratch, statuses, touched = [], [], set(), []
    for round_ in range(args.rounds):
        began = time.perf_counter()
        change = warm.update_obstacles(obstacles(round_))
        parts["update"].append(time.perf_counter() - began)
        touched.append(change)
        result = answer(warm, parts)
        incremental.append(time.perf_counter() - began)
        statuses.add(result.status.value)

        began = time.perf_counter()
        fresh = FibrationPlanner(Scene(scenario.scene.arm, obstacles(round_)))
        fresh_parts["new planner"].append(time.perf_counter() - began)
        result = answer(fresh, fresh_parts)
        scratch.append(time.perf_counter() - began)
        statuses.add(result.status.value)
    where = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in places)
    print(f"paper_5r, one circle r={radius} moving between {where}{' (on the path)' if args.cutting else ''}, "
          f"{args.rounds} rounds"
          f"{', stages built first' if args.stages else ''}; answers: {sorted(statuses)}")
    print(f"update_obstacles + plan: median {statistics.median(incremental) * 1e3:.1f} ms, "
          f"worst {max(incremental) * 1e3:.1f} ms")
    print("  of which (medians): " + ", ".join(f"{name} {statistics.median(values) * 1e3:.1f} ms"
                                               for name, values in parts.items() if values and any(values)))
    print("  per update (medians): " + ", ".join(f"{key} {statistics.median(c[key] for c in touched):g}"
                                                 for key in touched[0]))
    print(f"new planner + plan:      median {statistics.median(scratch) * 1e3:.1f} ms, "
          f"worst {max(scratch) * 1e3:.1f} ms")
    print("  of which (medians): " + ", ".join(f"{name} {statistics.median(values) * 1e3:.1f} ms"
                                               for name, values in fresh_parts.items() if values and any(values)))


if __name__ == "__main__":
    main()
