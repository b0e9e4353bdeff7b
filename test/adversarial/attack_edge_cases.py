"""Targeted geometric edge cases, each answer refereed independently.

PYTHONPATH=$PWD nice -n 10 .venv/bin/python test/adversarial/attack_edge_cases.py \
    [--count 20] [--only caged_poly,limit_touch,limit_wall,vertex_gap,pocket_thick,huge_slot,thick_long_edge]
    [--budget 3]

feasible  -> dense joint-space interpolation (max joint step 2e-4 rad) with shapely exact
             distances of every link (minus the link radius) to every obstacle, and joint limits;
             plus harness.check_feasible (the independent checker).
infeasible -> torus_oracle.decide (continuous joints, n <= 3) or harness.box_oracle (limits),
             then witness planners (attack.refute_infeasible).
"""
from __future__ import annotations

import collections
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from oracles import torus_oracle  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402

OUT = HERE / "thick_rounding"


def fk(lengths, q):
    phi = np.cumsum(q, axis=-1)
    steps = np.asarray(lengths) * np.stack([np.cos(phi), np.sin(phi)], -1).swapaxes(-1, -2)
    pts = np.cumsum(steps.swapaxes(-1, -2), axis=-2)
    return np.concatenate([np.zeros(pts.shape[:-2] + (1, 2)), pts], axis=-2)


def geoms(scene):
    out = []
    for o in scene.obstacles:
        if isinstance(o, Circle):
            out.append(("c", np.asarray(o.center), o.radius))
        else:
            out.append(("p", Polygon(o.shell, o.holes), None))
    return out


def dense_check(scene, query, positions, step=2e-4):
    """(ok, detail, min clearance) by dense sampling with shapely exact distances."""
    q = np.asarray(positions, dtype=float)
    arm = scene.arm
    lower, upper = arm.lower, arm.upper
    if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
        return False, "outside joint limits", None
    if not np.allclose(q[0], query.start, atol=1e-9):
        return False, "first point not start", None
    tipq = fk(arm.link_lengths, q[-1])[-1]
    if np.linalg.norm(tipq - np.asarray(query.goal)) > query.goal_tolerance:
        return False, "tip not within tolerance", None
    pieces = []
    for a, b in zip(q[:-1], q[1:]):
        m = max(1, int(math.ceil(np.abs(b - a).max() / step)))
        t = np.arange(m)[:, None] / m
        pieces.append(a + t * (b - a))
    pieces.append(q[-1:])
    samples = np.vstack(pieces)
    pts = fk(arm.link_lengths, samples)
    n = arm.n
    worst = math.inf
    where = None
    gs = geoms(scene)
    for k in range(n):
        a, b = pts[:, k], pts[:, k + 1]
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        for kind, g, r in gs:
            if kind == "c":
                d = shapely.distance(lines, Point(*g)) - r
            else:
                d = shapely.distance(lines, g)
            d = d - arm.link_radius
            i = int(np.argmin(d))
            if d[i] < worst:
                worst, where = float(d[i]), (k + 1, i, samples[i].tolist())
    if worst <= 0:
        return False, f"link {where[0]} penetrates {-worst:.3e} m at sample {where[1]} q={where[2]}", worst
    return True, "", worst


def rot(v, a):
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def poly(points):
    return PolygonObstacle(tuple((float(x), float(y)) for x, y in points))


# ---- scene kinds -------------------------------------------------------------------------------
def caged_poly(rng):
    """3R: links 1,2 hemmed by square posts, link 3 in a polygonal ring around joint 3 with one
    opening; thick links sometimes."""
    lengths = np.array([1.0, 0.9, rng.uniform(0.3, 0.6)])
    radius = float(rng.choice([0.0, 0.0, 0.01, 0.03]))
    start = rng.uniform(-math.pi, math.pi, 3)
    pts = fk(lengths, start)
    phi = np.cumsum(start)
    obstacles = []
    for k in range(2):
        for side in (1, -1):
            c = pts[k] + 0.8 * lengths[k] * np.array([math.cos(phi[k]), math.sin(phi[k])])
            nrm = np.array([-math.sin(phi[k]), math.cos(phi[k])])
            h = rng.uniform(0.04, 0.1)
            gap = rng.uniform(0.005, 0.06) + radius
            cc = c + side * (gap + h) * nrm
            ang = rng.uniform(0, math.pi / 2)
            obstacles.append(poly([cc + rot(np.array([h, 0]), ang + j * math.pi / 2) for j in range(4)]))
    # a ring (polygon with a hole: not needed) of m triangles around joint 3 at distance d
    P = pts[2]
    m = int(rng.integers(3, 7))
    d = lengths[2] * rng.uniform(0.5, 0.95)
    opening = rng.uniform(0, 2 * math.pi)
    for j in range(m):
        a = opening + (j + 0.5) * 2 * math.pi / (m + 1) + 0.5 * 2 * math.pi / (m + 1)
        dirv = np.array([math.cos(a), math.sin(a)])
        tip = P + (d + radius) * dirv
        w = rng.uniform(0.02, 0.08)
        obstacles.append(poly([tip, tip + 0.08 * dirv + w * rot(dirv, math.pi / 2),
                               tip + 0.08 * dirv - w * rot(dirv, math.pi / 2)]))
    goal_dir = rng.uniform(0, 2 * math.pi)
    goal = P + lengths[2] * rng.uniform(0.5, 1.0) * np.array([math.cos(goal_dir), math.sin(goal_dir)])
    if rng.random() < 0.3:
        goal = rng.uniform(-1, 1, 2) * 1.8
    return Scene(Arm(tuple(lengths), link_radius=radius), tuple(obstacles)), start, goal, 0.02


def limit_touch(rng):
    """2R/3R: joint 1 (sometimes 2) limited exactly at the angle where the link touches a
    polygon vertex (or a circle), or a hair either side."""
    n = int(rng.integers(2, 4))
    lengths = rng.uniform(0.5, 1.0, n)
    radius = float(rng.choice([0.0, 0.0, 0.02]))
    start = rng.uniform(-2.5, 2.5, n)
    joint = int(rng.integers(0, 2))
    pts = fk(lengths, start)
    phi = np.cumsum(start)
    # obstacle: a vertex at distance s*l from pivot, at angle phi+delta
    pivot = pts[joint]
    delta = rng.uniform(0.3, 1.5) * rng.choice([-1, 1])
    s = rng.uniform(0.3, 0.95) * lengths[joint]
    vdir = phi[joint] + delta
    vertex = pivot + s * np.array([math.cos(vdir), math.sin(vdir)])
    # the link touches the vertex (with its radius) when its angle is vdir -/+ asin(radius/s)
    touch = vdir - math.copysign(math.asin(min(1.0, radius / s)), delta)
    outward = np.array([math.cos(vdir), math.sin(vdir)])
    tang = rot(outward, math.pi / 2) * math.copysign(1, delta)
    w = rng.uniform(0.05, 0.2)
    obstacles = [poly([vertex, vertex + w * tang + 0.3 * w * outward, vertex + w * tang - 0.3 * w * outward])]
    # relative joint limit: angle of joint relative = absolute - previous absolute
    prev = phi[joint - 1] if joint > 0 else 0.0
    eps = float(rng.choice([0.0, 0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6]))
    bound = touch - prev + (-eps if delta > 0 else eps)
    other = start[joint] - rng.uniform(0.2, 3.0) * math.copysign(1, delta)
    limits = [None] * n
    limits[joint] = (min(bound, other), max(bound, other))
    if rng.random() < 0.4 and n > 2:
        j2 = 2
        limits[j2] = (start[j2] - rng.uniform(0, 1), start[j2] + rng.uniform(0, 1))
    goal = fk(lengths, start + rng.uniform(-1.5, 1.5, n))[-1]
    if rng.random() < 0.3:
        # a goal near the touching configuration
        q = start.copy()
        q[joint] = bound
        goal = fk(lengths, q)[-1]
    arm = Arm(tuple(lengths), link_radius=radius, joint_limits=tuple(limits))
    return Scene(arm, tuple(obstacles)), start, goal, 0.02


def vertex_gap(rng):
    """2R/3R: two polygons with vertices pointed at each other across link 1's sweep (or link
    2's), gap = 2 * radius + eps: the link must pass through the gap."""
    n = int(rng.integers(2, 4))
    lengths = rng.uniform(0.5, 1.0, n)
    radius = float(rng.choice([0.0, 0.01, 0.05]))
    joint = 0
    s = rng.uniform(0.3, 0.9) * lengths[0]
    a = rng.uniform(-math.pi, math.pi)
    centre = s * np.array([math.cos(a), math.sin(a)])
    normal = np.array([math.cos(a), math.sin(a)])   # the gap's axis is radial: the link sweeps through
    eps = float(rng.choice([1e-3, 1e-6, 1e-9, 0.0, -1e-9, 1e-4]))
    half = radius + eps / 2
    # the vertices sit at centre +- (half) along the radial direction? no: the link passes through
    # sideways, so the gap is along the radial direction: one vertex nearer the base, one farther
    v1 = centre - half * normal
    v2 = centre + half * normal
    # the link would then pass only if the gap is on the link... the link passes through the gap
    # only if the link line covers both. Use tangential vertices instead:
    tangent = rot(normal, math.pi / 2)
    # obstacles: wedges pointing at the link's path from inside (towards base) and outside
    w = rng.uniform(0.05, 0.2)
    o1 = poly([v1, v1 - w * normal + w * tangent, v1 - w * normal - w * tangent])
    o2 = poly([v2, v2 + w * normal + w * tangent, v2 + w * normal - w * tangent])
    obstacles = [o1, o2]
    # but then the link through centre is blocked by both (it covers them). Instead: the link 1
    # must not reach: make the gap tangential, wedges along the sweep, one each side? A link
    # sweeping through the tangential direction meets a wedge whose tip is on the radial line:
    # use wedges pointing tangentially at the sweep line from both sides of the link's circle
    # path at radius s: v = centre +- half * tangent is a slot the link cannot pass lengthwise.
    # Simplest meaningful scene: a slot across the sweep, tips on a line perpendicular to the
    # link at angle a, and link 2 must fold to pass. Keep both variants.
    if rng.random() < 0.5:
        v1 = centre + (half) * tangent + 0.0 * normal
        v2 = centre - (half) * tangent
        # these lie beside the link when the link is at angle a: the link passes between the tips
        o1 = poly([v1, v1 + w * tangent + w * normal, v1 + w * tangent - w * normal])
        o2 = poly([v2, v2 - w * tangent + w * normal, v2 - w * tangent - w * normal])
        obstacles = [o1, o2]
    start = rng.uniform(-math.pi, math.pi, n)
    goal = fk(lengths, rng.uniform(-math.pi, math.pi, n))[-1]
    return Scene(Arm(tuple(lengths), link_radius=radius), tuple(obstacles)), start, goal, 0.02


def pocket_thick(rng):
    """2R/3R thick links, the last link's tip in a shallow notch of a wall polygon."""
    n = int(rng.integers(2, 4))
    lengths = rng.uniform(0.5, 1.0, n)
    radius = float(rng.uniform(0.02, 0.1))
    start = rng.uniform(-math.pi, math.pi, n)
    pts = fk(lengths, start)
    phi = np.cumsum(start)
    tipp = pts[-1]
    u = np.array([math.cos(phi[-1]), math.sin(phi[-1])])
    t = rot(u, math.pi / 2)
    depth = radius * rng.uniform(0.2, 1.5)
    width = radius * rng.uniform(1.9, 3.0)
    gap = float(rng.choice([1e-3, 1e-5, 1e-8]))
    front = tipp + (radius + gap) * u   # wall face beyond the tip... the notch around the tip
    W = rng.uniform(0.2, 0.6)
    D = rng.uniform(0.1, 0.3)
    notch_face = front
    wall_face = notch_face - depth * u
    shell = [wall_face + W * t, wall_face + 0.5 * width * t, notch_face + 0.5 * width * t,
             notch_face - 0.5 * width * t, wall_face - 0.5 * width * t, wall_face - W * t,
             wall_face - W * t + D * u + depth * u, wall_face + W * t + D * u + depth * u]
    # the notch goes INTO the wall (away from the arm): wall_face is nearer the arm than notch face
    shell = [wall_face + W * t, wall_face + 0.5 * width * t, notch_face + 0.5 * width * t + depth * 0 * u,
             notch_face - 0.5 * width * t, wall_face - 0.5 * width * t, wall_face - W * t,
             notch_face - W * t + D * u, notch_face + W * t + D * u]
    # wall_face = notch_face - depth*u is NEARER the base; the tip is inside the notch: check free
    obstacles = [poly(shell)]
    if rng.random() < 0.5:
        c = rng.uniform(-1, 1, 2) * lengths.sum()
        obstacles.append(Circle(tuple(map(float, c)), float(rng.uniform(0.05, 0.2))))
    goal = fk(lengths, rng.uniform(-math.pi, math.pi, n))[-1]
    return Scene(Arm(tuple(lengths), link_radius=radius), tuple(obstacles)), start, goal, 0.02


def huge_slot(rng):
    """2R, huge coordinates: two long walls (1e3..1e4 m edges) forming a slot of width
    2 * radius + eps across link 1's circle; link 1 must pass along the slot."""
    lengths = rng.uniform(0.5, 1.0, 2) * 1.0
    radius = float(rng.choice([0.0, 0.01])) * lengths[0]
    a = rng.uniform(-math.pi, math.pi)
    u = np.array([math.cos(a), math.sin(a)])
    t = rot(u, math.pi / 2)
    eps = float(10 ** rng.uniform(-11, -4)) * lengths[0]
    half = radius + eps / 2
    far = 9000.0
    # walls parallel to u (radial), passing half beside the origin's ray, starting at distance
    # s from the base and running to `far` (beyond reach)
    s = rng.uniform(0.2, 0.8) * lengths[0]
    walls = []
    for side in (1, -1):
        base = side * half * t
        walls.append(poly([base + s * u, base + far * u, base + far * u + side * 50 * t,
                           base + s * u + side * 50 * t]))
    start = np.array([a, 0.0])
    # goal: with link 1 in the slot, the tip of the arm somewhere reachable or elsewhere
    goal = fk(lengths, np.array([a, 0.0]))[-1] + rng.uniform(-1, 1, 2) * 0.02 * lengths[0]
    if rng.random() < 0.5:
        goal = fk(lengths, rng.uniform(-math.pi, math.pi, 2))[-1]
    return Scene(Arm(tuple(lengths), link_radius=radius), tuple(walls)), start, goal, 0.02 * lengths[0]


def limit_wall(rng):
    """2R/3R: joints 1-2 limited, an obstacle between start and goal so the only way round is
    through the limit's far side; limits placed near the blocking angles."""
    n = int(rng.integers(2, 4))
    lengths = rng.uniform(0.5, 1.0, n)
    radius = float(rng.choice([0.0, 0.0, 0.02, 0.05]))
    start = rng.uniform(-2.0, 2.0, n)
    limits = []
    for i in range(n):
        if i < 2 or rng.random() < 0.5:
            w = float(rng.choice([rng.uniform(0.5, 3.0), rng.uniform(3.0, 6.2), 2 * math.pi - 1e-9, 2 * math.pi + 1e-9]))
            low = start[i] - rng.uniform(0, w)
            if rng.random() < 0.2:
                low = start[i]   # the start on its lower limit
            limits.append((float(low), float(low + w)))
        else:
            limits.append(None)
    obstacles = []
    for _ in range(int(rng.integers(1, 4))):
        c = rng.uniform(-1, 1, 2) * lengths.sum()
        if rng.random() < 0.5:
            obstacles.append(Circle(tuple(map(float, c)), float(rng.uniform(0.1, 0.4))))
        else:
            h = rng.uniform(0.1, 0.3)
            ang = rng.uniform(0, 1)
            obstacles.append(poly([c + rot(np.array([h, 0]), ang + j * math.pi / 2) for j in range(4)]))
    q = np.array([rng.uniform(*l) if l else rng.uniform(-math.pi, math.pi) for l in limits])
    goal = fk(lengths, q)[-1]
    arm = Arm(tuple(lengths), link_radius=radius, joint_limits=tuple(limits))
    return Scene(arm, tuple(obstacles)), start, goal, 0.02


KINDS = {"limit_wall": limit_wall, "caged_poly": caged_poly, "limit_touch": limit_touch, "vertex_gap": vertex_gap,
         "pocket_thick": pocket_thick, "huge_slot": huge_slot}


def start_free(scene, start):
    pts = fk(scene.arm.link_lengths, np.asarray(start))
    best = math.inf
    for kind, g, r in geoms(scene):
        for k in range(scene.arm.n):
            line = LineString([pts[k], pts[k + 1]])
            d = (line.distance(Point(*g)) - r) if kind == "c" else line.distance(g)
            best = min(best, d - scene.arm.link_radius)
    return best


def referee(name, scenario, result, counts):
    status = result.status.value
    counts[f"{status}"] += 1
    if status == "feasible":
        ok, detail, worst = dense_check(scenario.scene, scenario.query, result.trajectory.positions)
        if not ok:
            return f"feasible but dense check: {detail}"
        other = harness.check_feasible(scenario, result)
        if other is not None:
            counts["harness_rejects"] += 1
            return f"feasible but independent checker: {other}"
        return None
    if status != "infeasible":
        counts[f"unknown_{result.reason.value if result.reason else None}"] += 1
        return None
    cert = result.certificate
    counts[f"cert_{cert.reason.value}_s{cert.stage}"] += 1
    tag = f"infeasible ({cert.reason.value}, stage {cert.stage})"
    if cert.reason.value == "start_in_collision":
        c = start_free(scenario.scene, scenario.query.start)
        if c > 1e-9:
            return f"{tag} but the start's shapely clearance is {c:.3e}"
        return None
    arm = scenario.scene.arm
    if arm.n <= 3:
        if arm.limited.any():
            verdict = harness.box_oracle(scenario, {2: 400, 3: 64}[arm.n])
        else:
            verdict = torus_oracle.decide(scenario, {2: 600, 3: 120}[arm.n])
        counts[f"oracle_{verdict}"] += 1
        if verdict == "feasible":
            return f"{tag} but the grid oracle finds a path of certainly free cells"
        if verdict == "infeasible":
            return None
    wrong = attack.refute_infeasible(scenario, cert, witness_budget=2.0, counts=counts)
    if wrong is None and not arm.limited.any():
        wrong = ompl_refutes(scenario, counts)
    return None if wrong is None else f"{tag}: {wrong}"


def ompl_refutes(scenario, counts, seconds=3.0):
    from benchmarks import ompl_peer
    from oracles.independent_checker import check_trajectory
    run = ompl_peer.plan(scenario.scene, scenario.query, "RRTConnect", seconds, 0)
    counts[f"ompl_{run.outcome}"] += 1
    if run.outcome != "feasible":
        return None
    for path in (run.simplified, run.positions):
        if path is None:
            continue
        ok, detail, worst = dense_check(scenario.scene, scenario.query, np.asarray(path))
        if ok and check_trajectory(scenario.scene, scenario.query, np.asarray(path)).ok:
            np.save(OUT / f"{scenario.name}_witness.npy", np.asarray(path))
            return f"OMPL RRTConnect path of {len(path)} points passes the dense check (min clearance {worst:.3e})"
    counts["ompl_path_rejected"] += 1
    return None


def thick_long_edge(count, seed, counts, total, trials=40000):
    """A thick 2R arm stretched along the x axis (q = 0: its float joint positions are exact), a
    huge triangle whose long edge passes within a few 1e-12 m of link 2's tip at the link radius.
    Truth is exact rational arithmetic on the float coordinates; the planner's float
    point-segment distance errs by ~ulp(1e4 m). A start truly colliding that the planner calls
    free (then "feasible"), or truly free that it calls colliding ("infeasible start_in_collision"),
    is a wrong answer (the goal is the start's own tip, so [start] is the only question)."""
    from fractions import Fraction as Fr
    from fibration_ros.core.verify import ArmChecker
    rng = np.random.default_rng(seed)
    r = 0.01
    arm = Arm((0.5, 0.5), link_radius=r)
    made = 0
    for trial in range(trials):
        if made >= count:
            break
        a = rng.uniform(-0.5, 0.5)
        nrm = np.array([math.cos(a), math.sin(a)])
        tan = np.array([-nrm[1], nrm[0]])
        P0 = np.array([1.0, 0.0]) + (r + rng.uniform(-3e-12, 3e-12)) * nrm
        far = rng.uniform(5000, 9000)
        A, B, C = (tuple(map(float, v)) for v in (P0 + far * tan, P0 - far * tan, P0 + 3000 * nrm))
        ax, ay, bx, by = map(Fr, (*A, *B))
        cross = (bx - ax) * (0 - ay) - (by - ay) * (1 - ax)
        L2 = (bx - ax) ** 2 + (by - ay) ** 2
        excess = cross * cross / L2 - Fr(r) ** 2     # d^2 - r^2: > 0 free, <= 0 collides
        scene = Scene(arm, (PolygonObstacle((A, B, C)),))
        checker = ArmChecker(scene)
        planner_free = bool((checker.link_clearances(np.zeros((1, 2)))[0] > 0).all())
        planner_contact = bool(checker.link_contacts(np.zeros((1, 2)))[0].any())
        if not ((excess <= 0 and planner_free) or (excess > 0 and planner_contact)):
            continue
        made += 1
        counts["scenes"] += 1
        query = Query((0.0, 0.0), (0.97, 0.0), 0.05)
        scenario = Scenario(f"thick_long_edge_{seed}_{made}", scene, query)
        result = FibrationPlanner(scene).plan(query, time_budget=2.0)
        status = result.status.value
        counts[status] += 1
        depth = float(excess) / (2 * r)
        problem = None
        if status == "feasible" and excess <= 0:
            problem = (f"feasible, but its first point (the start) collides: in exact arithmetic link 2's tip is "
                       f"{-depth:.2e} m inside the link radius of edge A-B")
        elif status == "infeasible" and excess > 0:
            problem = (f"infeasible ({result.reason.value}), but the start is free in exact arithmetic "
                       f"({depth:.2e} m beyond the link radius) and its tip is within the goal tolerance")
        print(f"  {scenario.name:28s} {status:10s} exact d-r {depth:+.2e}{'  WRONG ' + problem if problem else ''}",
              flush=True)
        if problem:
            total.append(f"{scenario.name}: {problem}")
            harness.record_wrong(OUT, scenario.name, problem, counts, scenario)


def main(argv=None):
    import argparse
    p = argparse.ArgumentParser()
    p.add_argument("--count", type=int, default=20)
    p.add_argument("--only", default=",".join(KINDS))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--budget", type=float, default=3.0)
    args = p.parse_args(argv)
    OUT.mkdir(exist_ok=True)
    total = []
    for kind in args.only.split(","):
        counts = collections.Counter()
        if kind == "thick_long_edge":
            began = time.perf_counter()
            thick_long_edge(args.count, args.seed, counts, total)
            counts["seconds"] = round(time.perf_counter() - began, 1)
            print(kind, dict(sorted(counts.items())), flush=True)
            continue
        began = time.perf_counter()
        rng = np.random.default_rng(1000 * args.seed + sum(map(ord, kind)))
        made = 0
        tries = 0
        while made < args.count and tries < 20 * args.count:
            tries += 1
            try:
                scene, start, goal, tol = KINDS[kind](rng)
            except Exception:   # noqa: BLE001 - an invalid draw
                counts["bad_draw"] += 1
                continue
            c = start_free(scene, start)
            if not c > 1e-12:
                counts["start_not_free"] += 1
                continue
            made += 1
            scenario = Scenario(f"{kind}_{args.seed}_{made}", scene,
                                Query(tuple(map(float, start)), tuple(map(float, goal)), float(tol)))
            try:
                result = FibrationPlanner(scene).plan(scenario.query, time_budget=args.budget)
            except Exception as error:   # noqa: BLE001
                counts["crash"] += 1
                traceback.print_exc()
                harness.record_wrong(OUT, f"crash_{scenario.name}", f"crash {error!r}", counts, scenario)
                continue
            try:
                problem = referee(kind, scenario, result, counts)
            except Exception as error:   # noqa: BLE001
                counts["referee_crash"] += 1
                traceback.print_exc()
                continue
            counts["scenes"] += 1
            print(f"  {scenario.name:28s} {result.status.value:10s} "
                  f"{(result.reason.value if result.reason else ''):28s}{'  WRONG ' + problem if problem else ''}",
                  flush=True)
            if problem:
                total.append(f"{scenario.name}: {problem}")
                harness.record_wrong(OUT, scenario.name, problem, counts, scenario)
        counts["seconds"] = round(time.perf_counter() - began, 1)
        print(kind, dict(sorted(counts.items())), flush=True)
    print(f"TOTAL wrong: {len(total)}")
    for w in total:
        print("WRONG", w)


if __name__ == "__main__":
    main()
