"""The start's contact certificate (ArmChecker.link_contacts / link_clearances) against
the truth: the real forward kinematics of the float joint values (60-digit Decimal cos/sin) and
60-digit distances to the obstacles' float coordinates (touching is contact: closed obstacles).

PYTHONPATH=$PWD nice -n 19 .venv/bin/python test/adversarial/attack_start_contact.py [--trials 3000]

Wrong: link_contacts says contact (-> infeasible start_in_collision) for a truly free start, or
link_clearances > 0 (certainly free) for a truly colliding link. Disagreements are then planned
(goal = the start's own tip) and the planner's answer recorded.
"""
from __future__ import annotations

import collections
import math
import sys
from decimal import Decimal as D, getcontext
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402
from fibration_ros.core.verify import ArmChecker  # noqa: E402
from fibration_ros.core.kinematics import joint_positions  # noqa: E402

getcontext().prec = 70
OUT = HERE / "float_touch"
PI = D("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899863")


def dcos_sin(x: D):
    # reduce to [-pi, pi]
    k = int((x / (2 * PI)).to_integral_value())
    y = x - k * 2 * PI
    c, s = D(0), D(0)
    term = D(1)
    i = 0
    # Taylor: sum (iy)^i / i!
    while True:
        if i % 4 == 0:
            c += term
        elif i % 4 == 1:
            s += term
        elif i % 4 == 2:
            c -= term
        else:
            s -= term
        i += 1
        term = term * y / i
        if abs(term) < D(10) ** -68 and i > 5:
            break
    return c, s


def true_points(lengths, q):
    phi = D(0)
    pts = [(D(0), D(0))]
    x, y = D(0), D(0)
    for l, qi in zip(lengths, q):
        phi += D(float(qi))
        c, s = dcos_sin(phi)
        x += D(float(l)) * c
        y += D(float(l)) * s
        pts.append((x, y))
    return pts


def pseg(p, a, b):
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = D(0) if L2 == 0 else ((px - ax) * dx + (py - ay) * dy) / L2
    t = min(D(1), max(D(0), t))
    cx, cy = ax + t * dx, ay + t * dy
    return ((px - cx) ** 2 + (py - cy) ** 2).sqrt()


def orient(p, q, r):
    v = (p[0] - r[0]) * (q[1] - r[1]) - (p[1] - r[1]) * (q[0] - r[0])
    return (v > 0) - (v < 0)


def seg_cross(a, b, c, d):
    s1, s2, s3, s4 = orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d)
    if s1 * s2 < 0 and s3 * s4 < 0:
        return True
    def onseg(p, q, r):
        return min(q[0], r[0]) <= p[0] <= max(q[0], r[0]) and min(q[1], r[1]) <= p[1] <= max(q[1], r[1])
    return ((s1 == 0 and onseg(a, c, d)) or (s2 == 0 and onseg(b, c, d)) or
            (s3 == 0 and onseg(c, a, b)) or (s4 == 0 and onseg(d, a, b)))


def inside_ring(p, ring):
    x, y = p
    inside = False
    n = len(ring)
    for i in range(n):
        (x1, y1), (x2, y2) = ring[i], ring[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            xi = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if xi > x:
                inside = not inside
    return inside


def true_clearance(scene, q):
    """min over links and obstacles of (distance - link radius), 60 digits; <= 0 collides."""
    pts = true_points(scene.arm.link_lengths, q)
    r = D(float(scene.arm.link_radius))
    best = None
    for o in scene.obstacles:
        for k in range(len(pts) - 1):
            a, b = pts[k], pts[k + 1]
            if isinstance(o, Circle):
                c = (D(o.center[0]), D(o.center[1]))
                d = pseg(c, a, b) - D(o.radius)
                d = max(d, D(0)) if d > 0 else d  # inside a circle: negative is contact anyway
            else:
                rings = [[(D(x), D(y)) for x, y in o.shell]] + [[(D(x), D(y)) for x, y in h] for h in o.holes]
                edges = [(ring[i], ring[(i + 1) % len(ring)]) for ring in rings for i in range(len(ring))]
                if any(seg_cross(a, b, c, e) for c, e in edges):
                    d = D(0)
                else:
                    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
                    ins = inside_ring(mid, rings[0]) and not any(inside_ring(mid, h) for h in rings[1:])
                    if ins:
                        d = D(0)
                    else:
                        d = min(min(pseg(a, c, e), pseg(b, c, e), pseg(c, a, b), pseg(e, a, b)) for c, e in edges)
            v = d - r
            best = v if best is None else min(best, v)
    return best


def unit(a):
    return np.array([math.cos(a), math.sin(a)])


def draw(rng, kind):
    n = int(rng.integers(2, 4))
    L = float(rng.choice([1.0, 10.0, 100.0, 1000.0]))
    if rng.random() < 0.5:
        lengths = [L * float(rng.choice([0.25, 0.5, 0.75, 1.0])) for _ in range(n)]
    else:
        lengths = list(rng.uniform(0.3, 1.0, n) * L)
    radius = float(rng.choice([0.0, 0.0, 0.01, 0.1, 1e-6])) * L
    q = np.zeros(n) if rng.random() < 0.4 else rng.uniform(-math.pi, math.pi, n)
    arm = Arm(tuple(lengths), link_radius=radius)
    pts = joint_positions(np.asarray(lengths), q[None])[0]
    k = int(rng.integers(0, n))
    a, b = pts[k], pts[k + 1]
    u = (b - a) / np.linalg.norm(b - a)
    nrm = np.array([-u[1], u[0]]) * rng.choice([-1, 1])
    at_tip = rng.random() < 0.5
    P = b if at_tip else a + rng.uniform(0.1, 0.9) * (b - a)
    w = (u if (at_tip and rng.random() < 0.5) else nrm)
    eps = float(rng.choice([0.0, 0.0, 1, -1]) * 10 ** rng.uniform(-16, -9)) * max(L, 1.0)
    obstacles = []
    if kind in ("circle_far", "mixed"):
        far = float(10 ** rng.uniform(3, 4)) * (1 if L < 100 else 10)
        R = far
        C = P + w * (R + radius + eps)
        obstacles.append(Circle((float(C[0]), float(C[1])), float(R)))
    if kind == "tiny_circle":
        R = float(10 ** rng.uniform(-15, -6)) * max(L, 1)
        C = P + w * (R + radius + eps)
        obstacles.append(Circle((float(C[0]), float(C[1])), float(R)))
    if kind == "end_on_circle":
        R = float(rng.choice([1e-9, 1e-3, 0.1, 10.0])) * L
        C = b + u * (R + radius)
        obstacles.append(Circle((float(C[0]), float(C[1])), float(R)))
    if kind in ("hole", "mixed"):
        # a big square with a hole; a hole edge (or vertex) at P + w (radius + eps)
        E = P + w * (radius + eps)
        t = np.array([-w[1], w[0]])
        big = float(10 ** rng.uniform(2, 4)) * max(L, 1)
        # hole: a triangle containing the arm side, with one edge through E perpendicular to w
        # (or a vertex at E) ; the hole region is on the -w side (where the link is)
        if rng.random() < 0.5:
            hole = [E + big * 0.5 * t, E - big * 0.5 * t, E - big * 0.9 * w]
        else:
            hole = [E, E - big * (w + 0.3 * t), E - big * (w - 0.3 * t)]
        ctr = E - big * 0.3 * w
        shell = [ctr + 2 * big * np.array(v) for v in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        hole_t = [tuple(map(float, v)) for v in hole]
        if orient_f(hole) > 0:
            hole_t = hole_t[::-1]
        obstacles.append(PolygonObstacle(tuple(tuple(map(float, v)) for v in shell), (tuple(hole_t),)))
    if kind == "float_touch":
        # zero radius: a thin wedge with its vertex exactly at the float point P, pointing away
        arm = Arm(tuple(lengths), link_radius=0.0)
        ww = nrm if not at_tip else (u if rng.random() < 0.5 else nrm)
        t = np.array([-ww[1], ww[0]])
        s = float(rng.uniform(0.05, 0.5)) * L
        wedge = [P, P + s * ww + 0.2 * s * t, P + s * ww - 0.2 * s * t]
        obstacles.append(PolygonObstacle(tuple(tuple(map(float, v)) for v in wedge)))
    return Scene(arm, tuple(obstacles)), q


def orient_f(tri):
    (ax, ay), (bx, by), (cx, cy) = tri
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def main():
    import argparse
    p = argparse.ArgumentParser()
    p.add_argument("--trials", type=int, default=1500)
    p.add_argument("--kinds", default="circle_far,tiny_circle,end_on_circle,hole,mixed,float_touch")
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--plan", type=int, default=3, help="plans per kind of agreeing scenes (sanity)")
    args = p.parse_args()
    OUT.mkdir(exist_ok=True)
    wrong = []
    for kind in args.kinds.split(","):
        rng = np.random.default_rng(args.seed * 1000 + sum(map(ord, kind)))
        counts = collections.Counter()
        planned = 0
        for trial in range(args.trials):
            try:
                scene, q = draw(rng, kind)
                checker = ArmChecker(scene)
            except Exception as e:  # noqa: BLE001
                counts["bad_draw"] += 1
                continue
            truth = true_clearance(scene, q)
            contact = bool(checker.link_contacts(q[None])[0].any())
            free = bool((checker.link_clearances(q[None])[0] > 0).all())
            tfree = truth > 0
            counts[f"truth_{'free' if tfree else 'coll'}_planner_{'contact' if contact else 'free' if free else 'near'}"] += 1
            bad = (contact and tfree) or (free and not tfree)
            if not bad and planned >= args.plan:
                continue
            planned += 0 if bad else 1
            tipq = joint_positions(np.asarray(scene.arm.link_lengths), q[None])[0][-1]
            tol = 1e-3 * sum(scene.arm.link_lengths)
            name = f"{kind}_{args.seed}_{trial}"
            sc = Scenario(name, scene, Query(tuple(map(float, q)), tuple(map(float, tipq)), tol))
            res = FibrationPlanner(scene).plan(sc.query, time_budget=1.0)
            st = res.status.value
            why = res.certificate.reason.value if st == "infeasible" else (res.reason.value if res.reason else "")
            problem = None
            if st == "feasible" and not tfree:
                problem = f"feasible, but the start truly collides (true clearance {float(truth):.3e} m)"
            elif st == "infeasible" and tfree:
                problem = f"infeasible ({why}), but the start is truly free (true clearance {float(truth):.3e} m) and its tip is the goal"
            elif bad:
                problem_note = f"checker disagrees (contact={contact}, free={free}, truth {float(truth):.3e}) planner {st} {why}"
                print("  NOTE", name, problem_note, flush=True)
            print(f"  {name:28s} truth {float(truth):+.3e} {st:10s} {why:24s}{'  WRONG ' + problem if problem else ''}", flush=True)
            if problem:
                wrong.append(f"{name}: {problem}")
                harness.record_wrong(OUT, name, problem, counts, sc)
        print(kind, dict(sorted(counts.items())), flush=True)
    print("TOTAL wrong", len(wrong))
    for w in wrong:
        print("WRONG", w)


if __name__ == "__main__":
    main()
