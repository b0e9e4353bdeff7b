"""Benchmark problems, written as scenario YAML files in test/benchmarks/scenes/.

Three sources:
- A generated family of n-link arms (n = 3 ... 100, total length 4 m) among seeded random circles
  and convex polygons, each n with a feasible and an infeasible instance. Both answers are true by
  construction, not by trusting any planner:
  * feasible: obstacles are only accepted if the straight joint-space motion from the start to a
    chosen goal configuration stays clear of them (the independent checker proves that motion),
    and the goal is that configuration's tip;
  * infeasible: two small posts beside link 1 pin it to a sector, and the goal lies on the far
    side, farther than the remaining links reach from anywhere link 1's tip can be.
- OMPL's planar-manipulator problems rebuilt in our format: the "corridor" and "constricted"
  worlds of demos/PlanarManipulator (PlanarManipulatorPolyWorld.h) and the "horn" of
  demos/KinematicChainBenchmark.cpp. Their differences from the originals are in MODEL_NOTES.
- The hard classes of scene_classes.py: trapped arms, caged last links, cluttered 3R/4R scenes.

Run as a script to (re)write the YAML files; the benchmark runner does that itself.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import shapely
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.scenario_file import parse_scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle  # noqa: E402
from oracles.independent_checker import Clearance, check_trajectory, joint_positions  # noqa: E402

SCENE_DIR = HERE / "scenes"
FAMILY_SIZES = (3, 4, 5, 7, 10, 15, 20, 50, 100)
TOTAL_LENGTH = 4.0
# Clearance the generated feasible instances keep along their witness motion, so that a planner
# working at a finite resolution has room (and the instance is not decided by a graze).
WITNESS_CLEARANCE = 0.05
CAGED_LINK_FROM = 20  # infeasible family instances with more links than this get a long link 1
LONG_FIRST_LINK = 0.4

MODEL_NOTES = {
    "corridor": "OMPL PlanarManipulator 'corridor': unit chain, base at (0, gap/2), world box "
                "[0, 1.25]^2. Rebuilt with the base moved to the origin (everything shifted by "
                "-base); the world box becomes a frame obstacle 1 cm outside the box (OMPL only "
                "requires the joints, not the links' interiors, to stay in the box, and the base "
                "sits on its edge); OMPL's joint limits [-pi, pi] and self-collision are dropped "
                "(our links do not self-collide, joints are continuous); the start is OMPL's "
                "(all joints 1e-7) and the goal is its end-effector position, tolerance 1e-3 as "
                "in the demo raised to 0.01.",
    "constricted": "OMPL PlanarManipulator 'constricted': unit chain, base at (0, 0.5), the first "
                   "half of the chain in a 2/n wide channel, a plate separating start and goal. "
                   "Same changes as 'corridor'.",
    "horn": "OMPL KinematicChainBenchmark 'horn': chain of n links of length 1/n curled inside a "
            "horn of two polylines of zero thickness, eps = ln(n)/n. Rebuilt with the walls as "
            "2 mm thick polygons (our obstacles need area); the start is OMPL's start "
            "configuration, the goal is the tip of OMPL's goal configuration (q1 = pi - 0.001, "
            "the rest 0), tolerance 0.01; OMPL's self-collision test and the 1 mm stub it adds at "
            "the tip are dropped.",
}


def _dump(path: Path, data: dict) -> None:
    parse_scenario(data, str(path))  # never write a file our own loader would reject
    path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))


def _round(points, digits=6):
    return [[round(float(x), digits), round(float(y), digits)] for x, y in points]


def _links(n: int, rng: np.random.Generator) -> list[float]:
    raw = rng.uniform(0.8, 1.2, n)
    return [round(float(v), 6) for v in raw / raw.sum() * TOTAL_LENGTH]


def _random_obstacle(rng: np.random.Generator, radius_range=(1.0, 3.9)):
    """A circle or a convex polygon (hull of random points) somewhere in the reach annulus."""
    r = rng.uniform(*radius_range)
    a = rng.uniform(-math.pi, math.pi)
    center = np.array([r * math.cos(a), r * math.sin(a)])
    size = rng.uniform(0.12, 0.35)
    if rng.random() < 0.5:
        return {"circle": {"center": _round([center])[0], "radius": round(size, 4)}}
    points = center + rng.uniform(-size, size, (7, 2))
    hull = shapely.MultiPoint(points).convex_hull
    return {"polygon": _round(list(hull.exterior.coords)[:-1])}


def _obstacle(entry):
    if "circle" in entry:
        return circle_obstacle(entry["circle"]["center"], entry["circle"]["radius"])
    return polygon_obstacle(entry["polygon"])


def feasible_instance(n: int, seed: int, count: int = 8) -> dict:
    rng = np.random.default_rng(seed)
    lengths = _links(n, rng)
    arm = Arm(tuple(lengths))
    # A start and a goal configuration whose tips are far apart (different half-planes), joined
    # by a straight joint-space motion that becomes the instance's feasibility witness.
    start = rng.uniform(-0.6, 0.6, n)
    start[0] = rng.uniform(-math.pi, math.pi)
    goal_q = start + rng.uniform(-0.6, 0.6, n)
    goal_q[0] = start[0] + rng.choice([-1, 1]) * rng.uniform(1.8, 2.6)
    # Witness configurations so dense that no arm point moves more than WITNESS_CLEARANCE / 2
    # between neighbours: with every one of them that clear, the whole motion is clear (the
    # checker's argument), and each candidate obstacle costs one vectorized clearance pass.
    reach = np.cumsum(np.asarray(lengths)[::-1])[::-1]
    samples = int(np.ceil(np.abs(goal_q - start) @ reach / (WITNESS_CLEARANCE / 2))) + 1
    witness = np.linspace(start, goal_q, samples)
    goal = joint_positions(lengths, goal_q)[-1]
    obstacles = []
    for _ in range(400):
        if len(obstacles) == count:
            break
        entry = _random_obstacle(rng)
        if Clearance(Scene(arm, (_obstacle(entry),))).of(witness).min() > WITNESS_CLEARANCE:
            obstacles.append(entry)
    scene = Scene(arm, tuple(_obstacle(e) for e in obstacles))
    proof = check_trajectory(scene, Query(tuple(start), tuple(goal), 0.02), witness[[0, -1]])
    assert proof.ok, f"feasible instance n={n} lost its witness: {proof.detail}"
    return _scenario(f"family_{n:02d}r_feasible",
                     f"Generated (seed {seed}): {n} links, total length {TOTAL_LENGTH} m, "
                     f"{len(obstacles)} random circles and convex polygons accepted only if the "
                     f"straight joint-space motion from the start to a goal configuration keeps "
                     f"{WITNESS_CLEARANCE} m clear of them. Feasible by construction.",
                     "feasible", lengths, obstacles, start, goal)


def _scenario(name, description, expect, lengths, obstacles, start, goal) -> dict:
    return {"name": name, "description": description, "expect": expect,
            "robot": {"link_lengths": lengths}, "obstacles": obstacles,
            "start": [round(float(v), 6) for v in start], "goal": _round([goal])[0],
            "goal_tolerance": 0.02}


def infeasible_instance(n: int, seed: int, count: int = 6, half: float = 0.35) -> dict:
    """Link 1 caged in a sector by two posts; the goal is beyond reach from that sector.

    ``half``: half-width of the sector link 1 is pinned to (rad)."""
    rng = np.random.default_rng(seed)
    lengths = _links(n, rng)
    if n > CAGED_LINK_FROM:
        # 4 m shared by 50 or 100 links leaves link 1 too short for its cage to keep the goal out
        # of reach; give it LONG_FIRST_LINK and share the rest (n <= 20 keep their seeded arms).
        lengths = [LONG_FIRST_LINK] + [round(v * (TOTAL_LENGTH - LONG_FIRST_LINK) / sum(lengths[1:]), 6)
                                       for v in lengths[1:]]
    arm = Arm(tuple(lengths))
    l1, rest = lengths[0], sum(lengths[1:])
    middle = rng.uniform(-math.pi, math.pi)
    post_r, post_radius = 0.6 * l1, 0.12 * l1
    posts = [{"circle": {"center": _round([[post_r * math.cos(middle + s * (half + 0.15)),
                                            post_r * math.sin(middle + s * (half + 0.15))]])[0],
                         "radius": round(post_radius, 6)}} for s in (-1, 1)]
    # Joint 2 lies on the arc of radius l1 within the sector; the goal sits opposite, just inside
    # the total reach, and farther than `rest` from every point of that arc (checked below).
    goal_distance = TOTAL_LENGTH - 0.05
    goal = goal_distance * np.array([math.cos(middle + math.pi), math.sin(middle + math.pi)])
    arc = np.linspace(middle - half - 0.15, middle + half + 0.15, 400)
    pivots = l1 * np.stack([np.cos(arc), np.sin(arc)], axis=1)
    margin = np.linalg.norm(pivots - goal, axis=1).min() - rest
    assert margin > 0.1, f"caged instance n={n} is not infeasible by construction ({margin})"
    # The start: link 1 in the middle of the sector, the rest random but collision-free.
    scene_posts = tuple(_obstacle(p) for p in posts)
    for _ in range(1000):
        start = rng.uniform(-0.8, 0.8, n)
        start[0] = middle + rng.uniform(-0.5, 0.5) * half
        if Clearance(Scene(arm, scene_posts)).of(start[None])[0] > 0.02:
            break
    else:
        raise RuntimeError(f"no free start for the caged instance n={n}")
    obstacles = list(posts)
    start_config = start[None]
    for _ in range(400):
        if len(obstacles) == count + 2:
            break
        entry = _random_obstacle(rng)
        if Clearance(Scene(arm, (_obstacle(entry),))).of(start_config)[0] > 0.02:
            obstacles.append(entry)
    return _scenario(f"family_{n:02d}r_infeasible",
                     f"Generated (seed {seed}): {n} links, total length {TOTAL_LENGTH} m. Two posts "
                     f"at radius {post_r:.3f} pin link 1 to a {2 * half + 0.3:.2f} rad sector; the "
                     f"goal, on the far side, is {margin:.3f} m beyond what links 2..{n} reach from "
                     f"any point link 1's tip can be. Plus {len(obstacles) - 2} random obstacles. "
                     f"Infeasible by construction.", "infeasible", lengths, obstacles, start, goal)


def _box(x0, y0, x1, y1, shift):
    return {"polygon": _round(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]) - shift)}


def _frame(lo, hi, shift, margin=0.01, wall=0.2):
    """OMPL's world bounds as an obstacle: a square ring just outside the box [lo, hi]^2."""
    inner = np.array([[lo - margin] * 2, [hi + margin, lo - margin], [hi + margin] * 2,
                      [lo - margin, hi + margin]])
    outer = np.array([[lo - margin - wall] * 2, [hi + margin + wall, lo - margin - wall],
                      [hi + margin + wall] * 2, [lo - margin - wall, hi + margin + wall]])
    return {"polygon": _round(outer - shift), "holes": [_round(inner - shift)]}


def corridor(n: int) -> dict:
    length = 1.0 / n
    gap = length * (1.1 * math.pi + math.log(n) / n)
    w = 1.25 * 0.5 - gap
    base = np.array([0.0, gap / 2.0])
    goal = np.array([(w + gap) * 0.95, min(4.0 * gap, 0.5)])
    return _ompl_scene(f"ompl_corridor_{n:02d}", n, [
        _box(0.0, gap, w, 1.25 - gap, base), _box(w + gap, gap, 1.25, 1.25 - gap, base),
        _frame(0.0, 1.25, base)], goal - base, [1e-7] * n, MODEL_NOTES["corridor"])


def constricted(n: int) -> dict:
    gap = math.log10(n) / n * 2.0
    inner_gap = 1.0 / n
    base = np.array([0.0, 0.5])
    obstacles = [_box(0.0, 0.0, 0.5, 0.5 - inner_gap, base), _box(0.0, 0.5 + inner_gap, 0.5, 1.25, base),
                 _box(0.5 + gap, 0.5 + gap / 2, 1.0, 0.5 + gap, base), _frame(0.0, 1.25, base)]
    goal = np.array([0.75, 0.5 + 1.5 * gap])
    return _ompl_scene(f"ompl_constricted_{n:02d}", n, obstacles, goal - base, [1e-7] * n,
                       MODEL_NOTES["constricted"])


def horn(n: int, wall: float = 0.002) -> dict:
    eps = math.log(n) / n
    w = 1.0 / n
    walls = []
    for side, scale in ((-1, w * (1 + math.pi * eps)), (1, w * (1 - math.pi * eps))):
        x, y, theta = w, side * eps, 0.0
        points = [(x, y)]
        for _ in range(n - 1):
            theta += math.pi / n
            x, y = x + math.cos(theta) * scale, y + math.sin(theta) * scale
            points.append((x, y))
        outline = shapely.LineString(points).buffer(wall / 2, cap_style="flat", join_style="mitre")
        walls.append({"polygon": _round(list(outline.exterior.coords)[:-1], 7)})
    start = [0.0] + [math.pi / n] * (n - 1)
    goal_q = [math.pi - 0.001] + [0.0] * (n - 1)
    goal = joint_positions([w] * n, goal_q)[-1]
    return _ompl_scene(f"ompl_horn_{n:02d}", n, walls, np.round(goal, 7), start, MODEL_NOTES["horn"])


def _ompl_scene(name, n, obstacles, goal, start, note) -> dict:
    return {"name": name, "description": note, "robot": {"link_lengths": [1.0 / n] * n},
            "obstacles": obstacles, "start": [float(v) for v in start],
            "goal": _round([goal], 7)[0], "goal_tolerance": 0.01}


def problems() -> dict:
    """Every generated scene: name -> (builder, arguments), built only when asked for."""
    from benchmarks import scene_classes
    table = {}
    for n in FAMILY_SIZES:
        table[f"family_{n:02d}r_feasible"] = (feasible_instance, (n, 100 + n))
        table[f"family_{n:02d}r_infeasible"] = (infeasible_instance, (n, 200 + n))
    table.update({"ompl_corridor_10": (corridor, (10,)), "ompl_constricted_10": (constricted, (10,)),
                  "ompl_horn_10": (horn, (10,))})
    table.update(scene_classes.problems())
    return table


def generate(directory: Path = SCENE_DIR, names=None) -> list[Path]:
    """Write the generated scenes (all, or those in ``names``); unlabelled ones get labelled."""
    from benchmarks import scene_classes
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, (build, arguments) in problems().items():
        if names is not None and name not in names:
            continue
        problem = build(*arguments)
        if scene_classes.needs_label(problem):
            problem = scene_classes.label(problem, directory / "labels.json")
        path = directory / f"{problem['name']}.yaml"
        _dump(path, problem)
        paths.append(path)
    return paths


if __name__ == "__main__":
    for written in generate():
        print(written)
