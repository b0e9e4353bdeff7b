"""The hard scene classes: trapped arms, caged last links, cluttered 3R/4R scenes, and their labels.

- trapped_<n>r_feasible: circles hug the start arm on both sides (1.5-4 cm from the links); only
  those the straight joint-space motion to a goal configuration keeps TRAP_CLEARANCE clear of
  are kept, so that motion is a witness: feasible by construction.
- trapped_<n>r_infeasible: every link hugged at the start as well, and two posts pin link 1 to a
  narrow sector from which the goal is out of reach (scenes.infeasible_instance's argument):
  infeasible by construction.
- caged_<n>r_<seed>: like ../shared/targets/caged_link3_3r.yaml, links 1..n-1 hemmed in near the
  start and the last link caged between two posts beside its pivot; the goal is the tip of a
  random collision-free configuration far from the start's. The answer is not known by
  construction: see `label`.
- cluttered_<n>r_<seed>: 12-16 random circles and convex polygons, a random free start, the goal
  the tip of another random free configuration. Labelled by `label`.

`label` decides a scene by a whole-torus conservative grid when test/oracles/torus_oracle.py is present
(``torus_oracle.decide(scenario, cells_per_joint) -> "feasible" | "infeasible" | None``, from the
lift branch; ORACLE_CELLS per joint, 3R only). Without it (and at 4R),
the only proof available here is a path: the full-grid BFS baseline (grid_baseline.py, N = 64) is
run and its path, if the independent checker accepts it, proves "feasible". A BFS that finds no
path proves nothing about the continuous problem, so such a scene stays unlabelled (expect
absent) and no planner's "infeasible" on it is counted as correct or wrong.
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from fibration_ros.core.scenario_file import parse_scenario
from fibration_ros.core.scene import Arm, Query, Scene
from oracles.independent_checker import Clearance, check_trajectory, joint_positions

TRAP_GAP = (0.015, 0.04)      # metres between a hugging circle and the start arm
TRAP_CLEARANCE = 0.01         # what the witness motion keeps from every hugging circle
LABEL_GRID = 64               # the BFS baseline's cells per joint when it labels a scene
# torus oracle cells per joint (4.1 M cells at 3R); at 4R the N^4 cells that fit in memory (N = 40)
# decided none of our 4R scenes, so 4R scenes are labelled by the grid BFS path alone
ORACLE_CELLS = {3: 160}


def _scenes():
    from benchmarks import scenes  # scenes.py imports this module lazily; the helpers live there
    return scenes


def _hugging_circles(lengths, q, rng, per_link: int = 4) -> list[dict]:
    """Circles just beside the links of configuration q, alternating sides, along each link."""
    points = joint_positions(lengths, q)
    circles = []
    for k in range(len(lengths)):
        a, b = points[k], points[k + 1]
        direction = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-direction[1], direction[0]])
        for j in range(per_link):
            along = a + (b - a) * rng.uniform(0.2, 0.95)
            radius = rng.uniform(0.04, 0.1) * min(1.0, 4 * lengths[k])
            side = 1 if j % 2 == 0 else -1
            center = along + side * normal * (radius + rng.uniform(*TRAP_GAP))
            circles.append({"circle": {"center": [round(float(v), 6) for v in center],
                                       "radius": round(float(radius), 6)}})
    return circles


def trapped_feasible(n: int, seed: int) -> dict:
    s = _scenes()
    rng = np.random.default_rng(seed)
    lengths = s._links(n, rng)
    start = rng.uniform(-0.6, 0.6, n)
    start[0] = rng.uniform(-math.pi, math.pi)
    goal_q = start + rng.uniform(-0.5, 0.5, n)
    goal_q[0] = start[0] + rng.choice([-1, 1]) * rng.uniform(1.0, 2.0)
    reach = np.cumsum(np.asarray(lengths)[::-1])[::-1]
    # spaced so no arm point moves more than TRAP_CLEARANCE / 2 between witness samples: all of
    # them that clear makes the whole motion clear (the independent checker's argument)
    witness = np.linspace(start, goal_q, int(np.ceil(np.abs(goal_q - start) @ reach / (TRAP_CLEARANCE / 2))) + 1)
    arm = Arm(tuple(lengths))
    kept = [c for c in _hugging_circles(lengths, start, rng)
            if Clearance(Scene(arm, (s._obstacle(c),))).of(witness).min() > TRAP_CLEARANCE]
    for _ in range(100):  # a little clutter away from the witness
        if len(kept) >= 4 * n + 4:
            break
        entry = s._random_obstacle(rng)
        if Clearance(Scene(arm, (s._obstacle(entry),))).of(witness).min() > s.WITNESS_CLEARANCE:
            kept.append(entry)
    scene = Scene(arm, tuple(s._obstacle(e) for e in kept))
    goal = joint_positions(lengths, goal_q)[-1]
    proof = check_trajectory(scene, Query(tuple(start), tuple(goal), 0.02), witness[[0, -1]])
    assert proof.ok, f"trapped instance n={n} lost its witness: {proof.detail}"
    return s._scenario(f"trapped_{n:02d}r_feasible",
                       f"Generated (seed {seed}): {n} links; circles hug the start arm "
                       f"{TRAP_GAP[0]}-{TRAP_GAP[1]} m from its links, kept only where the straight "
                       f"joint-space motion to a goal configuration stays {TRAP_CLEARANCE} m clear. "
                       f"Feasible by construction ({len(kept)} obstacles).",
                       "feasible", lengths, kept, start, goal)


def trapped_infeasible(n: int, seed: int) -> dict:
    s = _scenes()
    data = s.infeasible_instance(n, seed, count=0, half=0.2)
    lengths, start = data["robot"]["link_lengths"], np.asarray(data["start"])
    arm = Arm(tuple(lengths))
    hugs = [c for c in _hugging_circles(lengths, start, np.random.default_rng(seed))
            if Clearance(Scene(arm, (s._obstacle(c),))).of(start[None])[0] > TRAP_GAP[0] / 2]
    data["obstacles"] += hugs
    data["name"] = f"trapped_{n:02d}r_infeasible"
    data["description"] += f" Plus {len(hugs)} circles hugging the start arm."
    return data


def _free_configuration(arm: Arm, clearance: Clearance, rng, away_from=None, minimum=1.0):
    for _ in range(4000):
        q = rng.uniform(-math.pi, math.pi, arm.n)
        tip = joint_positions(arm.link_lengths, q)[-1]
        if away_from is not None and np.linalg.norm(tip - away_from) < minimum:
            continue
        if clearance.of(q[None])[0] > 0.02:
            return q, tip
    raise RuntimeError("no free configuration found")


def caged_last_link(n: int, seed: int) -> dict:
    s = _scenes()
    rng = np.random.default_rng(seed)
    lengths = s._links(n, rng)
    arm = Arm(tuple(lengths))
    start = rng.uniform(-2.5, 2.5, n)
    points = joint_positions(lengths, start)
    obstacles = _hugging_circles(lengths[:-1], start[:-1], rng, per_link=2)
    # two posts beside the last link, close to its pivot, one on each side
    pivot, tip = points[-2], points[-1]
    direction = (tip - pivot) / lengths[-1]
    normal = np.array([-direction[1], direction[0]])
    for side in (1, -1):
        radius = 0.08 * lengths[-1] + 0.03
        center = pivot + direction * lengths[-1] * rng.uniform(0.25, 0.45) + side * normal * (radius + 0.03)
        obstacles.append({"circle": {"center": [round(float(v), 6) for v in center], "radius": round(radius, 6)}})
    scene = Scene(arm, tuple(s._obstacle(e) for e in obstacles))
    clearance = Clearance(scene)
    if clearance.of(start[None])[0] <= 0.01:
        obstacles = [e for e in obstacles if Clearance(Scene(arm, (s._obstacle(e),))).of(start[None])[0] > 0.01]
        scene = Scene(arm, tuple(s._obstacle(e) for e in obstacles))
        clearance = Clearance(scene)
    _, goal = _free_configuration(arm, clearance, rng, away_from=tip)
    return s._scenario(f"caged_{n:02d}r_{seed}",
                       f"Generated (seed {seed}): {n} links; links 1..{n - 1} hemmed in by circles "
                       f"near the start, the last link between two posts beside its pivot; the goal "
                       f"is the tip of a random free configuration at least 1 m from the start's tip.",
                       None, lengths, obstacles, start, goal)


def cluttered(n: int, seed: int) -> dict:
    s = _scenes()
    rng = np.random.default_rng(seed)
    lengths = s._links(n, rng)
    arm = Arm(tuple(lengths))
    obstacles = [s._random_obstacle(rng, (0.6, s.TOTAL_LENGTH - 0.1)) for _ in range(int(rng.integers(12, 17)))]
    clearance = Clearance(Scene(arm, tuple(s._obstacle(e) for e in obstacles)))
    start, tip = _free_configuration(arm, clearance, rng)
    _, goal = _free_configuration(arm, clearance, rng, away_from=tip)
    return s._scenario(f"cluttered_{n:02d}r_{seed}",
                       f"Generated (seed {seed}): {n} links among {len(obstacles)} random circles and "
                       f"convex polygons; random free start, the goal the tip of another random free "
                       f"configuration.", None, lengths, obstacles, start, goal)


def problems() -> dict:
    """Scene name -> builder of its scenario dict (labelled ones are labelled by `generate`)."""
    table = {}
    for n in (3, 5, 10):
        table[f"trapped_{n:02d}r_feasible"] = (trapped_feasible, (n, 400 + n))
        table[f"trapped_{n:02d}r_infeasible"] = (trapped_infeasible, (n, 500 + n))
    for n, seed in ((3, 601), (3, 602), (3, 603), (4, 611), (4, 612)):
        table[f"caged_{n:02d}r_{seed}"] = (caged_last_link, (n, seed))
    for n, seed in ((3, 701), (3, 702), (3, 703), (4, 711), (4, 712)):
        table[f"cluttered_{n:02d}r_{seed}"] = (cluttered, (n, seed))
    return table


LABELLED_CLASSES = ("caged_", "cluttered_")


def needs_label(data: dict) -> bool:
    return data["name"].startswith(LABELLED_CLASSES)


def _fingerprint(data: dict) -> str:
    keep = {k: data[k] for k in ("robot", "obstacles", "start", "goal", "goal_tolerance")}
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:16]


def label(data: dict, cache_path: Path) -> dict:
    """Fill ``expect`` and ``proof`` where something proves them; cached by scene content."""
    cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    key = _fingerprint(data)
    entry = cache.get(data["name"])
    try:
        from oracles import torus_oracle
    except ImportError:
        torus_oracle = None
    cells = ORACLE_CELLS.get(len(data["robot"]["link_lengths"]))
    oracle = torus_oracle is not None and cells is not None
    stale = entry is None or entry["fingerprint"] != key
    if not stale and entry["expect"] is None and oracle and entry["by"] != "torus_oracle":
        stale = True  # an oracle arrived: try again what the grid could not prove
    if stale:
        scenario = parse_scenario(data, data["name"])
        if oracle:
            expect, by = torus_oracle.decide(scenario, cells), "torus_oracle"
            proof = (f"whole-torus conservative grid, {cells} cells per joint" if expect else
                     f"unlabelled: the whole-torus conservative grid ({cells} cells per joint) "
                     f"decides neither way")
        else:
            expect, proof, by = _grid_label(scenario), None, "grid_baseline"
            proof = (f"full-grid BFS (N = {LABEL_GRID}) found a path the independent checker accepts"
                     if expect else f"unlabelled: the N = {LABEL_GRID} grid BFS found no path, which "
                     f"proves nothing for the continuous problem (no torus oracle installed)")
        entry = {"fingerprint": key, "expect": expect, "proof": proof, "by": by}
        cache[data["name"]] = entry
        cache_path.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n")
    data = dict(data)
    if entry["expect"] is not None:
        data["expect"] = entry["expect"]
    else:
        data.pop("expect", None)
    data["proof"] = f"{entry['proof']} ({entry['by']})"
    return data


def _grid_label(scenario) -> str | None:
    from benchmarks import grid_baseline
    run = grid_baseline.plan(scenario.scene, scenario.query, LABEL_GRID)
    if run.outcome == "feasible" and check_trajectory(scenario.scene, scenario.query, run.positions).ok:
        return "feasible"
    return None
