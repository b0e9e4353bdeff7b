"""stage_zero skips link_contacts when the start's certain clearances are all positive. Starts
that touch or penetrate an obstacle (a polygon vertex on a link or a joint, a link along an
edge, a circle or thick link at exactly the link's distance, tiny and huge coordinates) and
starts free by a hair are planned; referees:
- a start the independent checker (configuration_verdict / contact_depth) finds colliding or
  touching must never be answered feasible;
- START_IN_COLLISION only where the independent checker does not find the start free;
- the skip must agree with the rule it replaced: whenever the certain clearances are all
  positive, link_contacts(start) is all False (else the old rule would have certified).

    python test/adversarial/work_clock/start_contact_attack.py [--count N]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.result import Reason  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene, SceneError  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from oracles.independent_checker import configuration_verdict, contact_depth, joint_positions  # noqa: E402
from adversarial import harness  # noqa: E402

KINDS = ["vertex_on_link", "vertex_on_joint", "edge_along_link", "circle_touch", "circle_offset",
         "poly_offset", "link_inside_poly", "thick_vertex"]


def make(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    scale = float(10 ** rng.choice([-4, -2, 0, 0, 0, 2, 3.5]))
    lengths = rng.uniform(0.3, 1.0, n) * scale
    kind = KINDS[seed % len(KINDS)]
    radius = float(rng.choice([0.0, 0.0, 0.01, 0.1, 0.5])) * scale if kind not in ("edge_along_link",) else 0.0
    if kind == "thick_vertex" and radius == 0:
        radius = 0.05 * scale
    q = rng.uniform(-math.pi, math.pi, n)
    if rng.random() < 0.3:
        q = rng.integers(-2, 3, n) * (math.pi / 2)
    points = joint_positions(lengths, q)
    k = int(rng.integers(0, n))
    a, b = points[k], points[k + 1]
    d = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-d[1], d[0]])
    t = float(rng.choice([0.0, 1.0, rng.uniform(0, 1), 0.5]))
    p = a + t * (b - a)
    offset = float(rng.choice([0.0, 0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6])) * scale
    size = 0.2 * scale
    obstacles = []
    if kind in ("vertex_on_link", "thick_vertex"):
        # a triangle whose apex lies on the link (or radius + offset from it), body away from it
        apex = p + normal * (radius + offset)
        obstacles.append(PolygonObstacle(tuple(map(tuple, [apex, apex + size * (normal + d), apex + size * (normal - d)])),
                                         (), "apex"))
    elif kind == "vertex_on_joint":
        j = int(rng.integers(1, n + 1))
        apex = points[j] + normal * offset
        obstacles.append(PolygonObstacle(tuple(map(tuple, [apex, apex + size * (normal + d), apex + size * (normal - d)])),
                                         (), "apex"))
    elif kind == "edge_along_link":
        # a square one of whose edges runs along the link (overlapping part of it), shifted by offset
        e0, e1 = a + 0.25 * (b - a) + normal * offset, a + 0.75 * (b - a) + normal * offset
        obstacles.append(PolygonObstacle(tuple(map(tuple, [e0, e1, e1 + size * normal, e0 + size * normal])), (), "wall"))
    elif kind in ("circle_touch", "circle_offset"):
        r = size
        c = p + normal * (radius + r + (0.0 if kind == "circle_touch" else offset))
        obstacles.append(Circle(tuple(map(float, c)), float(r), "post"))
    elif kind == "poly_offset":
        s = p + normal * (radius + offset)
        obstacles.append(PolygonObstacle(tuple(map(tuple, [s - size * d, s + size * d, s + size * d + size * normal,
                                                           s - size * d + size * normal])), (), "slab"))
    elif kind == "link_inside_poly":
        # a big polygon holding the whole link k (a penetrating start), the base outside when k > 0
        lo, hi = np.minimum(a, b) - 0.05 * scale - radius, np.maximum(a, b) + 0.05 * scale + radius
        obstacles.append(PolygonObstacle(((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])), (), "box"))
    total = lengths.sum()
    goal = tuple(map(float, rng.uniform(-0.6, 0.6, 2) * total))
    arm = Arm(tuple(map(float, lengths)), link_radius=radius)
    try:
        scene = Scene(arm, tuple(obstacles))
        query = Query(tuple(map(float, q)), goal, 0.02 * scale)
    except SceneError:
        return None
    return Scenario(f"contact_{kind}_{seed}", scene, query), kind, offset


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=400)
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--budget", type=float, default=0.3)
    args = parser.parse_args()
    out = HERE / "found"
    tallies, wrong = {}, []
    for seed in range(args.first, args.first + args.count):
        made = make(seed)
        if made is None:
            continue
        scenario, kind, offset = made
        scene, query = scenario.scene, scenario.query
        try:
            planner = FibrationPlanner(scene)
        except SceneError:
            continue
        start = np.asarray(query.start, dtype=float)
        verdict = configuration_verdict(scene, start)
        depth = contact_depth(scene, start)
        float_clear = planner.validity.float_clearances(start)[0]
        certain = planner.validity.certain_clearances(float_clear, start)
        contacts = planner.validity.link_contacts(start)[0]
        problems = []
        if (certain > 0).all() and contacts.any():
            problems.append(f"certain clearances all > 0 ({certain.min():.3g}) yet link_contacts {contacts.tolist()}")
        # "touching" (within 1e-12 m) is either answer's right; only a contact the float positions
        # show (depth >= 0) refutes a free start
        if (certain > 0).all() and depth >= 0:
            problems.append(f"certain clearances all > 0 ({certain.min():.3g}) yet independent verdict {verdict} "
                            f"(depth {depth:.3g})")
        result = planner.plan(query, time_budget=args.budget)
        status = result.status.value
        reason = result.certificate.reason if result.certificate else None
        if status == "feasible":
            if verdict == "collides" or depth >= 0:
                problems.append(f"feasible from a start the independent checker calls {verdict} (depth {depth:.3g})")
            complaint = harness.check_feasible(scenario, result)
            if complaint:
                problems.append("referee: " + complaint)
        if reason == Reason.START_IN_COLLISION and verdict == "free":
            problems.append(f"START_IN_COLLISION for a start the independent checker calls free (depth {depth:.3g})")
        key = (kind, verdict, status if reason is None else reason.value)
        tallies[key] = tallies.get(key, 0) + 1
        if problems:
            wrong.append(scenario.name)
            print(scenario.name, kind, f"offset {offset:.3g}", verdict, status, reason, problems, flush=True)
            out.mkdir(exist_ok=True)
            (out / f"{scenario.name}.yaml").write_text(harness.scenario_yaml(scenario, "; ".join(problems)))
    for key in sorted(tallies):
        print(key, tallies[key])
    print(f"{sum(tallies.values())} starts, {len(wrong)} with a problem: {wrong}")


if __name__ == "__main__":
    main()
