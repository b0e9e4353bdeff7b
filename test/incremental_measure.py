"""Measure incremental obstacle updates (issue 14): on paper_5r, one small circle moves between two
places far from the path; each round times ``update_obstacles`` + ``plan`` on a warm planner
against a new planner + ``plan``, and prints the medians and worst cases (not a test: timings
depend on the machine's load).

    PYTHONPATH=. .venv/bin/python test/incremental_measure.py [--rounds 10] [--stages]

``--stages`` also builds every stage before planning (``stage_workspaces``), as the node's
planning process does for each job.
"""
import argparse
import statistics
import time

from fibration_ros.planner import FibrationPlanner
from fibration_ros.scene import Scene, circle_obstacle, load_scenario

SCENARIO = "config/paper_5r_scenario.yaml"
# far from the path from the start (upper right) to the goal (-2.2, -1.6), inside the reach
PLACES = [(2.6, 2.2), (2.4, 2.5)]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--stages", action="store_true")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    static, query = scenario.scene.obstacles, scenario.query

    def obstacles(round_):
        return static + (circle_obstacle(PLACES[round_ % 2], 0.1, "moving"),)

    parts = {"update": [], "stages": [], "plan": []}

    def answer(planner, record=False):
        began = time.perf_counter()
        if args.stages:
            planner.stage_workspaces(query.start)
        built = time.perf_counter()
        result = planner.plan(query, time_budget=2.0)
        if record:
            parts["stages"].append(built - began)
            parts["plan"].append(time.perf_counter() - built)
        return result

    warm = FibrationPlanner(Scene(scenario.scene.arm, obstacles(1)))
    answer(warm)
    incremental, scratch, statuses, touched = [], [], set(), []
    for round_ in range(args.rounds):
        began = time.perf_counter()
        change = warm.update_obstacles(obstacles(round_))
        parts["update"].append(time.perf_counter() - began)
        touched.append(change)
        result = answer(warm, record=True)
        incremental.append(time.perf_counter() - began)
        statuses.add(result.status.value)

        began = time.perf_counter()
        fresh = FibrationPlanner(Scene(scenario.scene.arm, obstacles(round_)))
        result = answer(fresh)
        scratch.append(time.perf_counter() - began)
        statuses.add(result.status.value)
    print(f"paper_5r, one circle r=0.1 moving between {PLACES[0]} and {PLACES[1]}, {args.rounds} rounds"
          f"{', stages built first' if args.stages else ''}; answers: {sorted(statuses)}")
    print(f"update_obstacles + plan: median {statistics.median(incremental) * 1e3:.1f} ms, "
          f"worst {max(incremental) * 1e3:.1f} ms")
    print("  of which (medians): " + ", ".join(f"{name} {statistics.median(values) * 1e3:.1f} ms"
                                               for name, values in parts.items() if values and any(values)))
    print("  per update (medians): " + ", ".join(f"{key} {statistics.median(c[key] for c in touched):g}"
                                                 for key in touched[0]))
    print(f"new planner + plan:      median {statistics.median(scratch) * 1e3:.1f} ms, "
          f"worst {max(scratch) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
