"""The compiled search checker, connected-lift infeasibility proofs (with
refinement), and incremental obstacle updates.

PYTHONPATH=$PWD nice -n 10 .venv/bin/python test/adversarial/attack_checker_lifts.py \
    [--scale 1.0] [--seed 4] [--only kernel,flow,plans,oracle,limits,updates]

Parts (each prints its counts; a WRONG line names a wrong answer and its scene is saved under
test/adversarial/thick_rounding/ with the wrong answer as its description):
- kernel: ``SearchChecker`` (numba, float even-odd count) against the reference ``ArmChecker``
  (shapely inside test) and the independent checker's verdict on configurations of adversarial
  scenes (base and links on / beside long polygon edges, vertices on links, collinear edges,
  holes, huge and tiny coordinates, link radius 0 and thick). Disagreements are counted: they
  are allowed (the kernel only steers), they show the attack reaches the kernel's weak spots.
- flow: the same scenes' kernel disagreements, planned: whenever the kernel says "colliding" for
  a free start, or "free" for a colliding start, the planner's answer must still be right (a
  colliding start: infeasible start_in_collision; a free start whose goal is its own tip:
  feasible or unknown, never infeasible).
- plans: planner answers on the adversarial scenes (starts 1e-9 .. 1e-6 m from long edges, goals
  across the arm's free region) refereed: feasible -> independent checker (``attack.referee``),
  infeasible -> stage-0 facts, witness planners, the limit-aware grid oracle, OMPL RRTConnect.
- oracle: the planner (default resolution, refinement allowed) against the whole-torus oracle
  ``torus_oracle.decide`` on the oracle's families at new seeds, and on new variants (thick
  links with the posts shrunk to match, square posts with a vertex pointing at the link, posts
  tangent to a link's sweep, shallow pockets, goals exactly on the tolerance circle of the
  start's own tip, 4R arms decided with OMPL instead); a planner "infeasible" where the oracle
  says "feasible", or where a checked OMPL path exists, is a soundness bug.
- limits: limited arms (the oracle returns None there): planner "infeasible" held against the
  limit-aware ``harness.box_oracle`` and witness planners.
- updates: one planner through a sequence of obstacle sets of the adversarial scenes and the
  oracle families (deferred and eager ``update_obstacles``), every answer against a fresh
  planner's on the same set (feasible vs infeasible is wrong), both refereed.
"""
from __future__ import annotations

import collections
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene, polygon_obstacle  # noqa: E402
from fibration_ros.search.search_checker import SearchChecker  # noqa: E402
from fibration_ros.core.verify import ArmChecker  # noqa: E402
from oracles.independent_checker import check_trajectory, configuration_verdict  # noqa: E402
from oracles import torus_oracle  # noqa: E402

THICK_ROUNDING = HERE / "thick_rounding"
SMALL = Resolution(base_grid=96, lattice_cell=0.06, fiber_samples=32, search_step=0.1, orientation_bins=32)


def record(name, wrong, counts, scenario, witness=None):
    THICK_ROUNDING.mkdir(exist_ok=True)
    harness.record_wrong(THICK_ROUNDING, name, wrong, counts, scenario, witness)


def tip(lengths, q):
    phi = np.cumsum(q)
    return np.array([np.dot(lengths, np.cos(phi)), np.dot(lengths, np.sin(phi))])


# ==== adversarial scenes for the kernel ==========================================================
def _poly(points, holes=(), name="p"):
    try:
        return polygon_obstacle([tuple(map(float, p)) for p in points],
                                holes=[[tuple(map(float, p)) for p in h] for h in holes], name=name)
    except TypeError:
        return PolygonObstacle(tuple(tuple(map(float, p)) for p in points),
                               tuple(tuple(tuple(map(float, p)) for p in h) for h in holes))
    except Exception:   # noqa: BLE001 - an invalid polygon: skip the draw
        return None


def kernel_scene(rng, kind: str):
    """(scene, start, goal) of one adversarial kind, or None. Coordinates in metres; the arm is
    scaled by ``scale`` with its obstacles."""
    n = int(rng.integers(2, 4))
    # 10 m arms at most: the planner's lattice cell is fixed in metres (0.04 m), so a 100 m arm's
    # stage lattice has ~1e8 cells (a 1 s plan ran for minutes at 2.7 GB: not a soundness test)
    scale = float(10 ** rng.choice([-3.0, 0.0, 0.0, 0.0, 1.0])) if kind != "huge_edge" else 1.0
    lengths = rng.uniform(0.5, 1.0, n) * scale
    radius = float(rng.choice([0.0, 0.0, 0.01, 0.1])) * scale
    start = rng.uniform(-math.pi, math.pi, n)
    points = np.vstack([[0.0, 0.0], np.cumsum(lengths[:, None] * np.stack([np.cos(np.cumsum(start)),
                                                                           np.sin(np.cumsum(start))], 1), 0)])
    obstacles = []
    gap = float(10 ** rng.uniform(-12, -6)) * max(scale, 1.0)
    if kind == "huge_edge":
        # a huge triangle whose long edge passes gap (+ radius) beside a joint of the start, on
        # the side away from the arm's links there
        k = int(rng.integers(0, n + 1))
        p = points[k]
        for angle in rng.uniform(0, 2 * math.pi, 64):
            d = np.array([math.cos(angle), math.sin(angle)])
            normal = np.array([-d[1], d[0]])
            others = np.delete(points, k, axis=0) - p
            if (others @ normal).min() > 2 * radius + 1e-3:
                break
        else:
            return None
        far = float(10 ** rng.uniform(3, 5))
        offset = p - (gap + radius) * normal
        a, b = offset - far * d, offset + far * d
        c = offset - far * normal
        obstacles.append(_poly([a, b, c]))
        # the links must be on the + side: keep the scene only if the start is free
    elif kind == "vertex_on_link":
        # a polygon vertex exactly (to rounding) on, or gap beside, a link: contact or free
        k = int(rng.integers(0, n))
        s = rng.uniform(0.1, 0.9)
        p = points[k] + s * (points[k + 1] - points[k])
        d = points[k + 1] - points[k]
        normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
        side = rng.choice([-1.0, 1.0])
        touch = rng.random() < 0.5
        v = p + side * normal * (radius + (0.0 if touch else gap))
        w = float(rng.uniform(0.05, 0.3)) * scale
        obstacles.append(_poly([v, v + side * normal * w + d / np.linalg.norm(d) * w,
                                v + side * normal * w - d / np.linalg.norm(d) * w]))
    elif kind == "collinear":
        # a polygon edge collinear with a link at gap (+ radius) beside it, overlapping it
        k = int(rng.integers(0, n))
        d = (points[k + 1] - points[k]) / np.linalg.norm(points[k + 1] - points[k])
        normal = np.array([-d[1], d[0]]) * rng.choice([-1.0, 1.0])
        offset = normal * (radius + (0.0 if rng.random() < 0.3 else gap))
        a = points[k] + offset + d * rng.uniform(-0.5, 0.5) * lengths[k]
        b = points[k + 1] + offset + d * rng.uniform(-0.5, 0.5) * lengths[k]
        w = float(rng.uniform(0.01, 0.2)) * scale
        obstacles.append(_poly([a, b, b + normal * w, a + normal * w]))
    elif kind == "hole":
        # the base inside a square hole of a big ring; a hole edge gap beside a joint
        k = int(rng.integers(0, n + 1))
        p = points[k]
        half = float(np.abs(points).max()) + float(rng.uniform(0.0, 0.5)) * scale
        # the side of the hole nearest the chosen joint passes gap + radius beside it
        side = int(rng.integers(0, 4))
        coord = p[side % 2] + (1 if side < 2 else -1) * (gap + radius)
        lo, hi = -half, half
        bounds = [lo, hi, lo, hi]   # x0, x1, y0, y1 of the hole
        if side == 0:
            bounds[1] = max(coord, p[0])
        elif side == 1:
            bounds[3] = max(coord, p[1])
        elif side == 2:
            bounds[0] = min(coord, p[0])
        else:
            bounds[2] = min(coord, p[1])
        x0, x1, y0, y1 = bounds
        outer = 10 * half + float(10 ** rng.uniform(0, 4)) * scale
        hole = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        obstacles.append(_poly([(-outer, -outer), (outer, -outer), (outer, outer), (-outer, outer)], [hole]))
    elif kind == "sliver":
        # a near-degenerate sliver triangle along a link (height 1e-9 .. 1e-3 m) gap beside it
        k = int(rng.integers(0, n))
        d = (points[k + 1] - points[k]) / np.linalg.norm(points[k + 1] - points[k])
        normal = np.array([-d[1], d[0]]) * rng.choice([-1.0, 1.0])
        base = points[k] + normal * (radius + gap)
        height = float(10 ** rng.uniform(-9, -3)) * scale
        length = float(rng.uniform(0.2, 3.0)) * lengths[k]
        obstacles.append(_poly([base - d * 0.1 * lengths[k], base + d * length,
                                base + d * 0.5 * length + normal * height]))
    else:
        raise ValueError(kind)
    if any(o is None for o in obstacles):
        return None
    # a few ordinary obstacles elsewhere
    for _ in range(int(rng.integers(0, 3))):
        c = rng.uniform(-1, 1, 2) * lengths.sum()
        obstacles.append(Circle(tuple(map(float, c)), float(rng.uniform(0.05, 0.2)) * scale))
    scene = Scene(Arm(tuple(map(float, lengths)), link_radius=radius), tuple(obstacles))
    # goal: the tip of a random configuration (often free) or the start's own tip
    if rng.random() < 0.4:
        goal = tip(lengths, start)
    else:
        goal = tip(lengths, rng.uniform(-math.pi, math.pi, n))
    return scene, start, goal, float(0.02 * scale)


def scale_of(scene):
    return round(float(sum(scene.arm.link_lengths)), 3)


KERNEL_KINDS = ("huge_edge", "vertex_on_link", "collinear", "hole", "sliver")


def attack_kernel(rng, count, counts, plan_budget=1.0, plan_share=0.3):
    """Kernel vs reference on the start and perturbed configurations; some scenes planned."""
    wrong = []
    for i in range(count):
        kind = KERNEL_KINDS[i % len(KERNEL_KINDS)]
        made = kernel_scene(rng, kind)
        if made is None:
            continue
        scene, start, goal, tolerance = made
        counts[f"kernel_{kind}"] += 1
        reference = ArmChecker(scene)
        search = SearchChecker(scene)
        q = np.vstack([start, start + rng.normal(0, 1e-6, (15, len(start))), start + rng.normal(0, 1e-2, (16, len(start)))])
        ref = reference.link_clearances(q).min(axis=1)
        ker = search.link_clearances(q).min(axis=1)
        if np.any((ref > 0) != (ker > 0)):
            counts["kernel_sign_disagrees"] += int(np.sum((ref > 0) != (ker > 0)))
            if (ref[0] > 0) != (ker[0] > 0):
                counts["kernel_start_sign_disagrees"] += 1
        verdict = configuration_verdict(scene, start)
        counts[f"start_{verdict}"] += 1
        kernel_wrong_at_start = (ref[0] > 0) != (ker[0] > 0)
        if not (kernel_wrong_at_start or rng.random() < plan_share):
            continue
        query = Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance)
        scenario = Scenario(f"{kind}_{i}", scene, query)
        try:
            result = FibrationPlanner(scene).plan(query, time_budget=plan_budget)
        except Exception as error:   # noqa: BLE001
            counts["crash"] += 1
            record(f"crash_{scenario.name}", f"crash {error!r}", counts, scenario)
            traceback.print_exc()
            continue
        counts["kernel_planned"] += 1
        print(f"  {scenario.name:28s} {result.status.value:10s} scale {scale_of(scene):g}", flush=True)
        if kernel_wrong_at_start:
            counts[f"kernel_wrong_start_planned_{result.status.value}"] += 1
        status = result.status.value
        if verdict == "collides" and status == "feasible":
            problem = "feasible though the start collides (independent verdict: collides)"
        elif verdict == "free" and status == "infeasible" and result.certificate.reason.value == "start_in_collision":
            problem = "infeasible start_in_collision though the start is free (independent verdict)"
        else:
            problem = attack.referee(scenario, result, counts, oracle_cells={2: 120, 3: 40}, witness_budget=1.0)
            if problem is None and status == "infeasible" and verdict == "free":
                problem = ompl_refutes(scenario, counts)
        if problem:
            wrong.append(f"{scenario.name}: {problem}")
            record(scenario.name, problem, counts, scenario)
    return wrong


# ==== OMPL as a witness =========================================================================
def ompl_refutes(scenario, counts, seconds=3.0, seeds=(0,)) -> str | None:
    if scenario.scene.arm.limited.any():
        return None
    try:
        from benchmarks import ompl_peer
    except Exception:   # noqa: BLE001
        counts["ompl_unavailable"] += 1
        return None
    for seed in seeds:
        run = ompl_peer.plan(scenario.scene, scenario.query, "RRTConnect", seconds, seed)
        counts[f"ompl_{run.outcome}"] += 1
        if run.outcome != "feasible":
            continue
        for path in (run.simplified, run.positions):
            if path is None:
                continue
            report = check_trajectory(scenario.scene, scenario.query, np.asarray(path))
            if report.ok:
                return f"OMPL RRTConnect path of {len(path)} points passes the independent checker"
        counts["ompl_path_rejected"] += 1
    return None


# ==== oracle families and new variants ===========================================================
def _square(center, half, angle):
    corners = [(center[0] + half * math.sqrt(2) * math.cos(angle + math.pi / 4 + j * math.pi / 2),
                center[1] + half * math.sqrt(2) * math.sin(angle + math.pi / 4 + j * math.pi / 2)) for j in range(4)]
    return PolygonObstacle(tuple(corners))


def variant(base: Scenario, kind: str, rng) -> Scenario | None:
    """A new scene derived from an oracle family scene (circles)."""
    scene, query = base.scene, base.query
    lengths = np.asarray(scene.arm.link_lengths)
    circles = [o for o in scene.obstacles if isinstance(o, Circle)]
    start = np.asarray(query.start)
    goal = np.asarray(query.goal)
    tol = query.goal_tolerance
    radius = 0.0
    obstacles = list(circles)
    if kind == "thick":
        radius = float(rng.uniform(0.005, 0.03))
        obstacles = [Circle(c.center, max(c.radius - radius, 1e-3)) for c in circles]
    elif kind == "squares":
        # each post a square, a vertex pointing at the arm's nearest point
        obstacles = []
        for c in circles:
            angle = rng.uniform(0, math.pi / 2)
            obstacles.append(_square(c.center, c.radius * float(rng.uniform(0.7, 1.0)), angle))
    elif kind == "tangent":
        # grow each post until it touches (to rounding) some link's sweep circle around its pivot
        points = np.vstack([[0, 0], np.cumsum(lengths[:, None] * np.stack([np.cos(np.cumsum(start)),
                                                                            np.sin(np.cumsum(start))], 1), 0)])
        obstacles = []
        for c in circles:
            centre = np.asarray(c.center)
            d = np.linalg.norm(points[:-1] - centre, axis=1)
            k = int(np.argmin(np.abs(d - lengths - c.radius)))
            r = d[k] - lengths[k]
            obstacles.append(Circle(c.center, float(r)) if 0 < r < 2 * c.radius else c)
    elif kind == "pocket":
        # each post a polygon with a shallow notch facing the base
        radius = float(rng.choice([0.0, 0.01, 0.02]))
        obstacles = []
        for c in circles:
            centre = np.asarray(c.center)
            facing = math.atan2(-centre[1], -centre[0])
            angles = facing + np.linspace(0, 2 * math.pi, 12, endpoint=False)
            ring = [centre + c.radius * np.array([math.cos(a), math.sin(a)]) for a in angles]
            depth = float(rng.uniform(0.2, 1.5)) * (radius if radius else 0.01)
            ring[0] = centre + (c.radius - depth) * np.array([math.cos(facing), math.sin(facing)])
            obstacles.append(PolygonObstacle(tuple(tuple(map(float, p)) for p in ring)))
    elif kind == "goal_edge":
        # the goal exactly on the tolerance circle of the start's own tip: feasible (the start is there)
        t = tip(lengths, start)
        a = rng.uniform(0, 2 * math.pi)
        goal = t + tol * np.array([math.cos(a), math.sin(a)])
    else:
        raise ValueError(kind)
    new_scene = Scene(Arm(tuple(lengths), link_radius=radius), tuple(obstacles))
    if configuration_verdict(new_scene, start) != "free":
        return None
    return Scenario(f"{base.name}_{kind}", new_scene, Query(tuple(start), tuple(map(float, goal)), tol))


FAMILIES = ("caged_link", "trapped_arm", "cluttered")
VARIANTS = ("plain", "thick", "squares", "tangent", "pocket", "goal_edge")


def oracle_case(scenario, counts, budget, cells):
    n = scenario.scene.arm.n
    began = time.perf_counter()
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    status = result.status.value
    levels = [t.get("level") for t in result.tried] if result.tried else []
    counts[f"planner_{status}"] += 1
    if result.certificate is not None:
        counts[f"cert_{result.certificate.reason.value}_stage{result.certificate.stage}"] += 1
    if status == "feasible":
        problem = attack.check_feasible(scenario, result, counts)
        return problem, result
    if status != "infeasible":
        return None, result
    # infeasible: the oracle (n <= 3), then OMPL
    oracle = torus_oracle.decide(scenario, cells[n]) if n in cells else None
    counts[f"oracle_{oracle}_vs_infeasible"] += 1
    if oracle == "feasible":
        return (f"infeasible ({result.certificate.reason.value}, stage {result.certificate.stage}) but the "
                f"torus oracle at {cells[n]} cells finds a path of certainly free cells"), result
    if oracle == "infeasible":
        return None, result
    return ompl_refutes(scenario, counts, seconds=4.0, seeds=(0, 1)), result


def attack_oracle(seeds, counts, budget=4.0, cells=None, ns=(2, 3, 4), kinds=VARIANTS):
    cells = cells or {2: 200, 3: 90}
    wrong = []
    rng = np.random.default_rng(41)
    for n in ns:
        for family in FAMILIES:
            seed = seeds[0]
            made = 0
            while made < len(seeds):
                base = torus_oracle.generated_scene(family, seed, n)
                seed += 1
                if base is None:
                    continue
                made += 1
                for kind in kinds:
                    scenario = base if kind == "plain" else variant(base, kind, rng)
                    if scenario is None:
                        continue
                    counts[f"oracle_cases_{n}r"] += 1
                    try:
                        problem, result = oracle_case(scenario, counts, budget, cells)
                    except Exception as error:   # noqa: BLE001
                        counts["crash"] += 1
                        traceback.print_exc()
                        record(f"crash_{scenario.name}", f"crash {error!r}", counts, scenario)
                        continue
                    if kind == "goal_edge" and result.status.value == "infeasible":
                        problem = problem or ("infeasible though the start's own tip is on the goal's "
                                              "tolerance circle")
                    if problem:
                        wrong.append(f"{scenario.name}: {problem}")
                        record(scenario.name, problem, counts, scenario)
                    print(f"  {scenario.name:28s} {result.status.value:10s} "
                          f"{result.stats.get('time_s', {}).get('total', 0):5.2f}s"
                          f"{'  WRONG' if problem else ''}", flush=True)
    return wrong


# ==== limited arms ===============================================================================
def attack_limits(seeds, counts, budget=2.0):
    wrong = []
    for seed in seeds:
        n = int(2 + seed % 2)
        scenario = attack.limits_scene(seed, n)
        if scenario is None:
            continue
        # also a caged family scene with tight limits around the start
        counts["limit_cases"] += 1
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
        problem = attack.referee(scenario, result, counts, oracle_cells={2: 160, 3: 48}, witness_budget=1.0)
        if problem:
            wrong.append(f"{scenario.name}: {problem}")
            record(scenario.name, problem, counts, scenario)
    rng = np.random.default_rng(77)
    for family in FAMILIES:
        for base in torus_oracle.generated_scenes(family, max(1, len(seeds) // 3), first_seed=500, n=3):
            arm = base.scene.arm
            start = np.asarray(base.query.start)
            limits = []
            for q in start:
                if rng.random() < 0.5:
                    limits.append(None)
                else:
                    width = float(rng.uniform(0.3, 4.0))
                    low = q - rng.uniform(0, width)
                    limits.append((float(low), float(low + width)))
            scene = Scene(Arm(arm.link_lengths, link_radius=arm.link_radius, joint_limits=tuple(limits)),
                          base.scene.obstacles)
            scenario = Scenario(base.name + "_limited", scene, base.query)
            counts["limit_cases"] += 1
            result = FibrationPlanner(scene).plan(scenario.query, time_budget=budget)
            problem = attack.referee(scenario, result, counts, oracle_cells={2: 160, 3: 48}, witness_budget=1.0)
            if problem:
                wrong.append(f"{scenario.name}: {problem}")
                record(scenario.name, problem, counts, scenario)
    return wrong


# ==== incremental updates ========================================================================
def attack_updates(seeds, counts, budget=1.0, steps=4):
    """Sequences over sets mixing oracle-family scenes and kernel scenes with one arm."""
    wrong = []
    for seed in seeds:
        rng = np.random.default_rng(900 + seed)
        family = FAMILIES[seed % 3]
        # most seeds draw no valid scene (at --scale 0.3 both of seed 4's did not: the part ran
        # nothing): try further seeds of the family until one does
        base = next((b for b in (torus_oracle.generated_scene(family, 2000 + seed + 1000 * k, 3)
                                 for k in range(100)) if b is not None), None)
        if base is None:
            counts["update_no_scene"] += 1
            continue
        arm, query = base.scene.arm, base.query
        pool = list(base.scene.obstacles)
        # extra obstacles: squares and near-tangent posts
        for _ in range(4):
            c = rng.uniform(-1, 1, 2) * sum(arm.link_lengths) * 0.8
            pool.append(_square(c, float(rng.uniform(0.05, 0.2)), float(rng.uniform(0, 1))))
        current = list(base.scene.obstacles)
        updated = FibrationPlanner(base.scene, SMALL)
        updated.plan(query, time_budget=budget)
        counts["update_sequences"] += 1
        for step in range(steps):
            action = rng.choice(["add", "remove", "move"])
            if action == "add" or len(current) < 2:
                current.append(pool[int(rng.integers(len(pool)))])
            elif action == "remove":
                current.pop(int(rng.integers(len(current))))
            else:
                k = int(rng.integers(len(current)))
                o = current[k]
                shift = rng.normal(0, 1e-3, 2)
                if isinstance(o, Circle):
                    current[k] = Circle(tuple(map(float, np.asarray(o.center) + shift)), o.radius)
                else:
                    current[k] = PolygonObstacle(tuple(tuple(map(float, np.asarray(p) + shift)) for p in o.shell), o.holes)
            current = list(dict.fromkeys(current))
            scene = Scene(arm, tuple(current))
            if configuration_verdict(scene, query.start) != "free":
                continue
            deferred = bool(rng.random() < 0.5)
            updated.update_obstacles(tuple(current), defer_stages=deferred)
            fresh = FibrationPlanner(scene, SMALL)
            for qi, q in enumerate([query, Query(query.start, tuple(tip(np.asarray(arm.link_lengths),
                                                                        rng.uniform(-3, 3, 3))), 0.02)]):
                here = Scenario(f"upd_{seed}_s{step}_q{qi}", scene, q)
                mine = updated.plan(q, time_budget=budget)
                theirs = fresh.plan(q, time_budget=budget)
                a, b = mine.status.value, theirs.status.value
                counts[f"pair_{a}_{b}"] += 1
                if {a, b} == {"feasible", "infeasible"}:
                    problem = f"updated planner says {a}, fresh planner says {b}"
                    wrong.append(f"{here.name}: {problem}")
                    record(here.name, problem, counts, here)
                    continue
                for who, result in (("updated", mine), ("fresh", theirs)):
                    if result.status.value == "infeasible":
                        oracle = torus_oracle.decide(here, 64)
                        counts[f"update_oracle_{oracle}"] += 1
                        if oracle == "feasible":
                            problem = f"{who} planner infeasible, torus oracle feasible"
                            wrong.append(f"{here.name}: {problem}")
                            record(f"{here.name}_{who}", problem, counts, here)
                    elif result.status.value == "feasible":
                        problem = attack.check_feasible(here, result, counts)
                        if problem:
                            wrong.append(f"{here.name} {who}: {problem}")
                            record(f"{here.name}_{who}", problem, counts, here)
    return wrong


PARTS = ("kernel", "oracle", "limits", "updates")


def main(argv=None):
    import argparse
    parser = argparse.ArgumentParser()
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--only", default=",".join(PARTS))
    parser.add_argument("--seed", type=int, default=4)
    parser.add_argument("--ns", default="2,3,4", help="arm sizes for the oracle part")
    parser.add_argument("--kinds", default=",".join(VARIANTS))
    parser.add_argument("--budget", type=float, default=4.0, help="planner budget in the oracle part")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    all_wrong = []
    for part in args.only.split(","):
        counts = collections.Counter()
        began = time.perf_counter()
        s = args.scale
        if part == "kernel":
            wrong = attack_kernel(rng, max(1, int(400 * s)), counts)
        elif part == "oracle":
            first = 3000 + 100 * args.seed
            wrong = attack_oracle(list(range(first, first + max(1, int(3 * s)))), counts, budget=args.budget,
                                  ns=tuple(int(x) for x in args.ns.split(",")), kinds=tuple(args.kinds.split(",")))
        elif part == "limits":
            wrong = attack_limits(list(range(args.seed * 100, args.seed * 100 + max(1, int(20 * s)))), counts)
        elif part == "updates":
            wrong = attack_updates(list(range(args.seed * 10, args.seed * 10 + max(1, int(8 * s)))), counts)
        else:
            raise SystemExit(f"unknown part {part}")
        harness.report_part(part, wrong, counts, began)
        all_wrong += wrong
    print(f"TOTAL wrong answers: {len(all_wrong)}")
    return all_wrong


if __name__ == "__main__":
    main()
