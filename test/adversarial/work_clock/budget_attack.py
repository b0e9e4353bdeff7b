"""Does FibrationPlanner.plan(query, time_budget=B) return within about B on scenes whose
nominal work-clock costs underestimate wall time (many-edge polygons, many obstacles, long
arms, fine lattices)? Prints wall time of the call, time_s.total, work_clock_s and the status.

    python test/adversarial/work_clock/budget_attack.py [case ...] [--budget B] [--old]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.resolution import Resolution  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402


def star(centre, size, vertices, rng):
    angles = np.sort(rng.uniform(0, 2 * math.pi, vertices))
    radii = size * rng.uniform(0.55, 1.0, vertices)
    pts = np.column_stack([centre[0] + radii * np.cos(angles), centre[1] + radii * np.sin(angles)])
    return tuple(map(tuple, pts.tolist()))


def ring_polygons(n_links, total, count, vertices, seed=0, inner=0.35, outer=0.95):
    """``count`` star polygons of ``vertices`` vertices each scattered in the annulus."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for i in range(count):
        r = rng.uniform(inner, outer) * total
        a = rng.uniform(-math.pi, math.pi)
        c = (r * math.cos(a), r * math.sin(a))
        if abs(a) < 0.5:   # keep the start (straight along +x) free
            continue
        obstacles.append(PolygonObstacle(star(c, 0.04 * total, vertices, rng), (), f"p{i}"))
    return tuple(obstacles)


def ring_circles(total, count, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        r = rng.uniform(0.35, 0.95) * total
        a = rng.uniform(-math.pi, math.pi)
        if abs(a) < 0.4:
            continue
        out.append(Circle((r * math.cos(a), r * math.sin(a)), 0.01 * total, f"c{i}"))
    return tuple(out)


def case(name):
    """(scene, query, resolution or None)"""
    if name == "poly_edges_5r":          # 40 polygons x 400 vertices = 16k edges
        arm = Arm((0.6,) * 5)
        obstacles = ring_polygons(5, 3.0, 40, 400, seed=1)
        goal = (-1.5, 1.2)
        return Scene(arm, obstacles), Query((0.0,) * 5, goal, 0.02), None
    if name == "poly_huge_5r":           # 6 polygons x 5000 vertices
        arm = Arm((0.6,) * 5)
        obstacles = ring_polygons(5, 3.0, 8, 5000, seed=2)
        return Scene(arm, obstacles), Query((0.0,) * 5, (-1.5, 1.2), 0.02), None
    if name == "circles_5r":             # 3000 circles
        arm = Arm((0.6,) * 5)
        return Scene(arm, ring_circles(3.0, 3000, seed=3)), Query((0.0,) * 5, (-1.5, 1.2), 0.02), None
    if name == "long_60r":               # 60R among 200 polygons of 60 vertices
        arm = Arm((0.05,) * 60)
        obstacles = ring_polygons(60, 3.0, 200, 60, seed=4)
        return Scene(arm, obstacles), Query((0.0,) * 60, (-1.5, 1.2), 0.02), None
    if name == "long_100r":
        arm = Arm((0.03,) * 100)
        obstacles = ring_polygons(100, 3.0, 60, 200, seed=5)
        return Scene(arm, obstacles), Query((0.0,) * 100, (-1.5, 1.2), 0.02), None
    if name == "fine_lattice_5r":        # a fine lattice and base grid
        arm = Arm((0.6,) * 5)
        obstacles = ring_polygons(5, 3.0, 20, 100, seed=6)
        res = Resolution(base_grid=1024, lattice_cell=0.01)
        return Scene(arm, obstacles), Query((0.0,) * 5, (-1.5, 1.2), 0.02), res
    if name == "fine_lattice_poly_8r":
        arm = Arm((0.4,) * 8)
        obstacles = ring_polygons(8, 3.2, 30, 600, seed=7)
        res = Resolution(lattice_cell=0.02)
        return Scene(arm, obstacles), Query((0.0,) * 8, (-1.5, 1.2), 0.02), res
    if name == "lift_edges_6r":          # base stage cheap (nothing within links 1-2's reach), lifts among 18k edges
        arm = Arm((0.5,) * 6)
        obstacles = ring_polygons(6, 3.0, 60, 300, seed=8, inner=0.45, outer=0.9)
        return Scene(arm, obstacles), Query((0.0,) * 6, (-1.5, 1.2), 0.02), None
    if name == "lift_edges_8r":
        arm = Arm((0.4,) * 8)
        obstacles = ring_polygons(8, 3.2, 80, 300, seed=9, inner=0.4, outer=0.9)
        return Scene(arm, obstacles), Query((0.0,) * 8, (-1.5, 1.2), 0.02), None
    if name == "lift_circles_8r":
        arm = Arm((0.4,) * 8)
        rng = np.random.default_rng(10)
        out = []
        for i in range(4000):
            r, a = rng.uniform(0.4, 0.9) * 3.2, rng.uniform(-math.pi, math.pi)
            if abs(a) > 0.4:
                out.append(Circle((r * math.cos(a), r * math.sin(a)), 0.01, f"c{i}"))
        return Scene(arm, tuple(out)), Query((0.0,) * 8, (-1.5, 1.2), 0.02), None
    raise KeyError(name)


CASES = ["poly_edges_5r", "poly_huge_5r", "circles_5r", "long_60r", "long_100r", "fine_lattice_5r",
         "fine_lattice_poly_8r"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("cases", nargs="*", default=CASES)
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--replan", action="store_true")
    args = parser.parse_args()
    from fibration_ros.planner.fibration_planner import prepare_search
    print(f"prepare_search {prepare_search():.2f} s (before any plan)", flush=True)
    for name in args.cases:
        scene, query, res = case(name)
        planner = FibrationPlanner(scene, **({} if res is None else {"resolution": res}))
        built = time.perf_counter()
        planner._search_checker(1.0)   # the compiled geometry (not part of the plan's budget either)
        built = time.perf_counter() - built
        began = time.perf_counter()
        if args.replan:
            result = planner.replan(query, np.array([query.start, query.start]), time_budget=args.budget)
        else:
            result = planner.plan(query, time_budget=args.budget)
        wall = time.perf_counter() - began
        t = result.stats.get("time_s", {})
        edges = sum(len(o.shell) for o in scene.obstacles if isinstance(o, PolygonObstacle))
        print(f"{name}: checker build {built:.2f} budget {args.budget} wall {wall:.2f} s total {t.get('total', float('nan')):.2f} "
              f"work {result.stats.get('work_clock_s', float('nan')):.3f} status {result.status.value} "
              f"obstacles {len(scene.obstacles)} edges {edges} "
              f"stages {t.get('stages', 0):.2f} lifts {{{', '.join(f'{k}: {v:.2f}' for k, v in t.items() if k.startswith(('lift', 'base')))}}} "
              f"verify {t.get('verify', 0):.2f} shortcut {t.get('shortcut', 0):.2f}", flush=True)


if __name__ == "__main__":
    main()
