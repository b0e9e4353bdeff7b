"""Does the planning budget hold on inputs that grow?

    .venv/bin/python test/benchmarks/budget_inputs.py [--budget 2] [--runs 1] [--skip-load] [scene ...]

Scene classes, each planned cold (shared caches forgotten) with the CLI's default resolution:
- far_stars_5r: the paper's 5R arm (l = 1.0, 1.0, 0.8, 0.6, 0.4; 3.8 m) and its start and goal,
  among 16 star polygons of 4096 vertices each (the node's max_polygon_points) about 60 m from
  the base, none in reach: a trivially feasible query with many far vertices.
- far_stars_paper_5r: the same stars added to paper_5r's own five polygons.
- long_3r: a 3R arm of 8 m links (24 m, the lattice capped at 1024 cells a side) with two posts
  out of the way; the goal lies 24.01 m out with a 0.02 m tolerance: only a nearly straight
  arm reaches it (the straight arm's tip is 0.01 m from the goal).
- long_3r_sliver: the same arm, the goal 24.0199 m out: the tolerance disk reaches 1e-4 m into
  the reach, a sliver of nearly straight arms.
- long_<scene>: test/benchmarks/scenes/<scene> scaled by 6 (arms of 20-26 m: the same problem, so
  the same answer), and long_caged_04r_612_20m scaled by 5 to 20 m, where the 0.04 m cell still
  fits the lattice (1004 cells a side, the largest). caged_04r_612 is not known either way and
  its search does not answer early: the whole stage chain, its guide and the heuristic run.
- tiny_tolerance_5r: paper_5r with a goal tolerance of 1e-300 on a 1 s budget.
Also the YAML load time of far_stars_5r (2 MB) with the pure-Python and the C loader, and with
``scenario_file.load_scenario``.

Prints per scene the planning wall time (a warm-up plan first pays the process's one-time
costs), the budget and the answer. Numbers are measured on whatever machine runs it, under
whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.planner import FibrationPlanner, forget_shared_caches  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario, parse_scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402

PAPER_5R = {
    "robot": {"link_lengths": [1.0, 1.0, 0.8, 0.6, 0.4]},
    "start": [0.5, 0.6, 0.5, 0.4, 0.2], "goal": [-2.2, -1.6], "goal_tolerance": 0.02,
}
PAPER_5R_OBSTACLES = [
    {"polygon": [[1.6, 0.4], [2.4, 0.4], [2.4, 1.2], [1.6, 1.2]]},
    {"polygon": [[-0.6, 1.8], [0.4, 1.6], [0.2, 2.4], [-0.5, 2.5]]},
    {"polygon": [[-2.6, -0.4], [-1.8, -0.6], [-1.6, 0.3], [-2.3, 0.5]]},
    {"polygon": [[0.6, -2.2], [1.4, -1.9], [1.1, -1.2], [0.5, -1.4]]},
    {"polygon": [[2.2, -1.4], [3.0, -1.0], [2.7, -0.4]]},
]


def star(center, vertices: int = 4096, outer: float = 2.0, inner: float = 1.0) -> list:
    """A star polygon: alternating outer and inner radii, so half its corners are convex."""
    angle = np.arange(vertices) * (2 * math.pi / vertices)
    radius = np.where(np.arange(vertices) % 2 == 0, outer, inner)
    points = np.asarray(center) + radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return [[round(float(x), 9), round(float(y), 9)] for x, y in points]


def far_stars(count: int = 16, distance: float = 60.0, vertices: int = 4096) -> list:
    return [{"name": f"star{i}",
             "polygon": star(distance * np.array([math.cos(2 * math.pi * i / count),
                                                  math.sin(2 * math.pi * i / count)]), vertices)}
            for i in range(count)]


def scenes() -> dict:
    stars = far_stars()
    heading = 1.0
    return {
        "far_stars_5r": ({**PAPER_5R, "name": "far_stars_5r", "obstacles": stars}, 2.0),
        "far_stars_paper_5r": ({**PAPER_5R, "name": "far_stars_paper_5r",
                                "obstacles": PAPER_5R_OBSTACLES + stars}, 2.0),
        "long_3r": ({"name": "long_3r", "robot": {"link_lengths": [8.0, 8.0, 8.0]},
                     "obstacles": [{"circle": {"center": [-10.0, -6.0], "radius": 1.5}},
                                   {"circle": {"center": [4.0, -15.0], "radius": 2.0}}],
                     "start": [0.5, 1.0, -0.5],
                     "goal": [24.01 * math.cos(heading), 24.01 * math.sin(heading)],
                     "goal_tolerance": 0.02}, 2.0),
        **{f"long_{name}": (scaled(HERE / "scenes" / f"{name}.yaml", 6.0), 2.0)
           for name in ("caged_03r_601", "caged_03r_602", "caged_03r_603", "caged_04r_611", "caged_04r_612",
                        "cluttered_03r_701", "cluttered_03r_702")},
        "long_3r_sliver": ({"name": "long_3r_sliver", "robot": {"link_lengths": [8.0, 8.0, 8.0]},
                            "obstacles": [{"circle": {"center": [-10.0, -6.0], "radius": 1.5}}],
                            "start": [0.5, 1.0, -0.5], "goal": [24.0199, 0.0], "goal_tolerance": 0.02}, 2.0),
        # scaled to 20 m, where the 0.04 m cell still fits the lattice: 1004 cells a side
        "long_caged_04r_612_20m": (scaled(HERE / "scenes" / "caged_04r_612.yaml", 5.0), 2.0),
        "tiny_tolerance_5r": ({**PAPER_5R, "name": "tiny_tolerance_5r", "obstacles": PAPER_5R_OBSTACLES,
                               "goal_tolerance": 1e-300}, 1.0),
    }


def scaled(path: Path, factor: float) -> dict:
    """A scenario with every length multiplied by ``factor`` (the same problem, a longer arm)."""
    import yaml
    data = yaml.safe_load(path.read_text())
    data["name"] = f"{data['name']}_x{factor:g}"
    data["robot"]["link_lengths"] = [factor * v for v in data["robot"]["link_lengths"]]
    for entry in data.get("obstacles") or []:
        if "circle" in entry:
            entry["circle"] = {"center": [factor * v for v in entry["circle"]["center"]],
                               "radius": factor * entry["circle"]["radius"]}
        else:
            entry["polygon"] = [[factor * x, factor * y] for x, y in entry["polygon"]]
    data["goal"] = [factor * v for v in data["goal"]]
    data["goal_tolerance"] = factor * data.get("goal_tolerance", 0.02)
    return data


def plan(data: dict, budget: float) -> tuple[float, str]:
    scenario = parse_scenario(data)
    forget_shared_caches()
    began = time.perf_counter()
    planner = FibrationPlanner(scenario.scene)
    result = planner.plan(Query(scenario.query.start, scenario.query.goal, scenario.query.goal_tolerance),
                          time_budget=budget)
    seconds = time.perf_counter() - began
    reason = result.unknown_reason.value if result.unknown_reason is not None else ""
    return seconds, f"{result.status.value} {reason}".strip()


def load_times(data: dict) -> None:
    import yaml
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "far_stars_5r.yaml"
        path.write_text(yaml.safe_dump(data, default_flow_style=None))
        text = path.read_text()
        print(f"far_stars_5r.yaml: {len(text) / 1e6:.1f} MB")
        for name, loader in (("yaml SafeLoader", yaml.SafeLoader),
                             ("yaml CSafeLoader", getattr(yaml, "CSafeLoader", None))):
            if loader is None:
                print(f"  {name}: not present")
                continue
            began = time.perf_counter()
            yaml.load(text, Loader=loader)
            print(f"  {name}: {time.perf_counter() - began:.2f} s")
        began = time.perf_counter()
        load_scenario(path)
        print(f"  scenario_file.load_scenario (parse and validate included): {time.perf_counter() - began:.2f} s")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--budget", type=float, default=None, help="override every scene's budget")
    parser.add_argument("--skip-load", action="store_true", help="skip the YAML load timing")
    parser.add_argument("names", nargs="*", help="scenes to run (default all)")
    args = parser.parse_args(argv)
    all_scenes = scenes()
    # the process's one-time costs (numba's import and its compiled kernels' load from the
    # cache, about 0.5 s) fall on a warm-up plan, not on the first scene measured
    plan({**PAPER_5R, "obstacles": PAPER_5R_OBSTACLES[:1]}, 1.0)
    for name, (data, budget) in all_scenes.items():
        if args.names and name not in args.names:
            continue
        budget = args.budget or budget
        for run in range(args.runs):
            seconds, answer = plan(data, budget)
            print(f"{name}: {seconds:.2f} s planning on a {budget:g} s budget "
                  f"(over by {max(0.0, seconds - budget):.2f} s): {answer}", flush=True)
    if not args.skip_load:
        load_times(all_scenes["far_stars_5r"][0])


if __name__ == "__main__":
    main()
