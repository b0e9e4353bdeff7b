"""Does the budget hold on dense geometry, and are such scenes decided?

    .venv/bin/python test/benchmarks/dense_inputs.py [--seeds 3] [--budget B] [class ...]

The classes (the paper's 5R arm, 3.8 m, its start; the goal the tip of a random configuration;
every shape placed in reach, clear of the start arm and of that goal configuration by at least
CLEARANCE, and of the other shapes: what a camera outline or a traced map puts in a workcell):
- blobs_5x5000: five outlines of 5,000 vertices each (a noisy circle, radius 0.3-0.45 m);
- blobs_16x4096: sixteen of 4,096 vertices (the node's default max_polygon_points), 0.2-0.3 m;
- blobs_16x4096_pose, blobs_16x4096_joints: the same, link radius 0.03, a pose or a joint goal
  (the goal configuration's tip pose, or the configuration itself);
- edges_36x400: 14,400 edges, 36 outlines of 400 vertices, 0.15-0.25 m;
- blobs_50x500: fifty outlines of 500 vertices, 0.1-0.18 m;
- circles_2597_pose: 2,597 circles of radius 0.01-0.03 m, a pose goal;
- hole_318: ../shared/adversarial/overrun_verify_hole_318.yaml (a 2R arm inside a 1,104-vertex
  hole; 1 s budget), the same file for every seed.

Each run plans in this process after a warm-up plan (the process's one-time costs paid, its
caches of earlier runs forgotten), and prints its wall time against the budget, the answer, the
peak resident memory during the plan (sampled every 5 ms) and where the time went; each class
then says how many of its runs were decided, and every feasible answer is checked by the
independent checker. The same scenes through the node: ``node_dense.py``.

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from oracles.independent_checker import check_trajectory, joint_positions  # noqa: E402
from repo_paths import SHARED  # noqa: E402

from fibration_ros.core.scenario_file import load_scenario, parse_scenario  # noqa: E402
from fibration_ros.core.scene import Arm, polygon_obstacle  # noqa: E402
from fibration_ros.planner import FibrationPlanner, forget_shared_caches, prepare_search  # noqa: E402

LENGTHS = (1.0, 1.0, 0.8, 0.6, 0.4)
START = (0.5, 0.6, 0.5, 0.4, 0.2)
CLEARANCE = 0.05      # m between a shape and the start arm, the goal arm, and another shape
# class: (shapes, vertices per shape (0: a circle), shape radius range, goal kind, link radius, budget)
CLASSES = {
    "blobs_5x5000": (5, 5000, (0.3, 0.45), "point", 0.0, 2.0),
    "blobs_16x4096": (16, 4096, (0.2, 0.3), "point", 0.0, 2.0),
    "blobs_16x4096_pose": (16, 4096, (0.2, 0.3), "pose", 0.03, 2.0),
    "blobs_16x4096_joints": (16, 4096, (0.2, 0.3), "joints", 0.03, 2.0),
    "edges_36x400": (36, 400, (0.15, 0.25), "point", 0.0, 2.0),
    "blobs_50x500": (50, 500, (0.1, 0.18), "point", 0.0, 2.0),
    "circles_2597_pose": (2597, 0, (0.01, 0.03), "pose", 0.0, 2.0),
}
HOLE_318 = SHARED / "adversarial" / "overrun_verify_hole_318.yaml"


def outline(center, radius: float, vertices: int, rng) -> list:
    """A traced outline: a circle whose radius wanders smoothly (+-15 %) with a little noise per
    vertex; the radius a function of the angle, so the polygon is simple."""
    angle = np.arange(vertices) * (2 * math.pi / vertices)
    wander = sum(rng.uniform(-0.05, 0.05) * np.cos(k * angle + rng.uniform(0, 2 * math.pi)) for k in (2, 3, 5))
    r = radius * (1 + wander + rng.uniform(-0.01, 0.01, vertices))
    points = np.asarray(center) + r[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return [[round(float(x), 7), round(float(y), 7)] for x, y in points]


def random_outlines(rng, count: int, vertices: tuple[int, int], spread: float = 2.5, hole: bool = True) -> list:
    """``count`` outlines of a vertex count in ``vertices`` at random in a square of half-width
    ``spread``, the first with a hole when ``hole``, none over the base (for the tests)."""
    obstacles = []
    while len(obstacles) < count:
        centre = rng.uniform(-spread, spread, 2)
        size = float(rng.uniform(0.15, 0.4))
        if np.linalg.norm(centre) < 1.3 * size + 0.1:
            continue
        shell = outline(centre, size, int(rng.integers(*vertices)), rng)
        holes = [outline(centre, 0.4 * size, 300, rng)[::-1]] if hole and not obstacles else []
        obstacles.append(polygon_obstacle(shell, holes))
    return obstacles


def _goal_configuration(arm: Arm, rng) -> np.ndarray:
    """A random configuration whose tip is at least 1.5 m from the start's."""
    start_tip = joint_positions(arm.link_lengths, np.asarray(START))[-1]
    while True:
        q = rng.uniform(-math.pi, math.pi, arm.n)
        if np.linalg.norm(joint_positions(arm.link_lengths, q)[-1] - start_tip) >= 1.5:
            return q


def _segments(q) -> np.ndarray:
    """(n, 4) the links of configuration q as segments."""
    points = joint_positions(LENGTHS, np.asarray(q, dtype=float))
    return np.hstack([points[:-1], points[1:]])


def _distance(point: np.ndarray, segments: np.ndarray) -> float:
    a, b = segments[:, :2], segments[:, 2:]
    t = np.clip(np.einsum("ij,ij->i", point - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t[:, None] * (b - a) - point, axis=1).min())


def dense_scene(name: str, seed: int) -> dict:
    """A scenario mapping of the class, reproducible from its seed."""
    count, vertices, sizes, kind, link_radius, _ = CLASSES[name]
    rng = np.random.default_rng(seed)
    arm = Arm(LENGTHS, link_radius=link_radius)
    goal_q = _goal_configuration(arm, rng)
    segments = np.concatenate([_segments(START), _segments(goal_q)])
    # circles may lie closer to each other than outlines (a point cloud's disks, not objects)
    gap = CLEARANCE if vertices else 0.005
    centres, radii, obstacles = np.zeros((count, 2)), np.zeros(count), []
    for _ in range(200 * count):
        if len(obstacles) == count:
            break
        size = float(rng.uniform(*sizes))
        outer = size * 1.17 if vertices else size   # the outline's largest radius
        distance = rng.uniform(outer + 0.1, sum(LENGTHS) - 0.2)
        angle = rng.uniform(-math.pi, math.pi)
        centre = distance * np.array([math.cos(angle), math.sin(angle)])
        placed = len(obstacles)
        if (np.linalg.norm(centres[:placed] - centre, axis=1) - radii[:placed] < outer + gap).any():
            continue
        if _distance(centre, segments) <= outer + CLEARANCE + link_radius:
            continue
        centres[placed], radii[placed] = centre, outer
        obstacles.append({"circle": {"center": [round(float(v), 7) for v in centre], "radius": round(size, 7)}}
                         if not vertices else {"polygon": outline(centre, size, vertices, rng)})
    tip = joint_positions(LENGTHS, goal_q)[-1]
    data = {"name": f"{name}_{seed}", "robot": {"link_lengths": list(LENGTHS), "link_radius": link_radius},
            "obstacles": obstacles, "start": list(START)}
    if kind == "point":
        data.update(goal=[float(tip[0]), float(tip[1])], goal_tolerance=0.02)
    elif kind == "pose":
        data.update(goal={"x": float(tip[0]), "y": float(tip[1]), "theta": float(np.sum(goal_q))},
                    goal_tolerance=0.02, goal_orientation_tolerance=0.05)
    else:
        data.update(goal_joints=[float(v) for v in goal_q], goal_joint_tolerance=0.02)
    return data


def scenario_of(name: str, seed: int):
    if name == "hole_318":
        return load_scenario(HOLE_318), 1.0
    return parse_scenario(dense_scene(name, seed)), CLASSES[name][5]


class PeakMemory:
    """The largest resident set size (bytes) seen while it runs, sampled every 5 ms."""

    def __init__(self):
        self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    @staticmethod
    def rss() -> int:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    def _sample(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, self.rss())
            self._stop.wait(0.005)

    def __enter__(self):
        self.peak = self.rss()
        self._thread.start()
        return self

    def __exit__(self, *_):
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, self.rss())


def where_time_went(stats: dict, top: int = 4) -> str:
    times = {k: v for k, v in stats.get("time_s", {}).items() if k not in ("total", "first_path")}
    biggest = sorted(times.items(), key=lambda kv: -kv[1])[:top]
    return ", ".join(f"{k} {v:.2f}" for k, v in biggest)


def run(name: str, seed: int, budget: float | None) -> dict:
    scenario, default_budget = scenario_of(name, seed)
    budget = budget or default_budget
    forget_shared_caches()
    with PeakMemory() as memory:
        began = time.perf_counter()
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget, seed=seed)
        wall = time.perf_counter() - began
    checked = ""
    if result.trajectory is not None:
        report = check_trajectory(scenario.scene, scenario.query, result.trajectory.positions)
        checked = "checker ok" if report.ok else f"CHECKER FAILED: {report.detail}"
    reason = f" ({result.unknown_reason.value})" if result.unknown_reason is not None else ""
    print(f"{scenario.name}: {wall:.2f} s on a {budget:g} s budget (over by {max(0.0, wall - budget):.2f} s), "
          f"{result.status.value}{reason}, peak {memory.peak / 2**20:.0f} MB; {where_time_went(result.stats)}"
          f"{'; ' + checked if checked else ''}", flush=True)
    return {"wall": wall, "budget": budget, "status": result.status.value, "peak": memory.peak, "checked": checked}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--budget", type=float, default=None, help="override every class's budget")
    parser.add_argument("names", nargs="*", help="classes to run (default all)")
    args = parser.parse_args(argv)
    names = args.names or [*CLASSES, "hole_318"]
    prepare_search()
    warm = parse_scenario({"robot": {"link_lengths": list(LENGTHS)}, "start": list(START), "goal": [-2.2, -1.6],
                           "obstacles": [{"polygon": outline((1.5, -1.5), 0.3, 64, np.random.default_rng(0))}]})
    FibrationPlanner(warm.scene).plan(warm.query, time_budget=1.0)
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}", flush=True)
    for name in names:
        runs = [run(name, seed, args.budget) for seed in range(1 if name == "hole_318" else args.seeds)]
        decided = sum(r["status"] != "unknown" for r in runs)
        worst = max(r["wall"] - r["budget"] for r in runs)
        print(f"== {name}: {decided}/{len(runs)} decided, worst wall - budget {worst:+.2f} s, "
              f"peak {max(r['peak'] for r in runs) / 2**20:.0f} MB", flush=True)


if __name__ == "__main__":
    main()
