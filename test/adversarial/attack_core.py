"""Adversarial attack on the planning core: exact geometry, the search checker, verification, updates.

PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/attack_core.py [--scale 1.0] [--only geometry,crossing,verify,updates,replan,repro]

Parts (each prints its counts; a WRONG line names a wrong answer, and its scene is saved under
test/adversarial/found/):
- geometry: ``_segments_touch_where_boxes_meet`` against ``_segments_touch`` on all pairs (must be
  bit-identical) and against exact rational arithmetic (fractions), on degenerate pairs (integer
  grids: collinear overlaps, shared endpoints, zero-length segments, equal axis coordinates where
  boxes meet exactly at a boundary; links through a vertex; huge, tiny and subnormal scales), in
  the broadcast shapes (N,1) x (1,E), (N,E) and 0-d; ``segment_segment_distance`` exactly 0 where
  they touch and the nearest-point distance elsewhere; ``ObstacleGeometry.segment_clearance``
  identical with the all-pairs touch test.
- crossing: the planner's validity checker (which decides the start-collision certificate)
  against exact rational point-in-polygon for the base (a link's first endpoint) beside long
  polygon edges; ``SearchChecker``'s misses there are counted (it is not the validity checker:
  as one, this attack found it giving a wrong start_in_collision; see checker_crossing/).
- verify: ``verify_trajectory`` (bounding-circle lower bounds beyond 0.3 m) against the
  independent checker and against the exact-everywhere verification, on random trajectories
  grazing polygons (gaps 1e-12 .. 1e-3 m), long slivers with large bounding circles, polygons
  with far vertices, vertices on a link's path; a wrong "ok" is a soundness bug, "not ok" for a
  free motion is counted as conservative.
- updates: planners updated with a random mix of deferred and eager updates, plans and replans,
  against a fresh planner per set (answers refereed, stage sets equal).
- replan: a planned trajectory cut by a new obstacle, replanned (repair) and refereed.
- repro: the reproducers in checker_crossing/.
"""
from __future__ import annotations

import collections
import math
import sys
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness  # noqa: E402
from fibration_ros.core import geometry  # noqa: E402
from fibration_ros.core import verify  # noqa: E402
from fibration_ros.stages.certificates import check_start  # noqa: E402
from fibration_ros.core.geometry import ObstacleGeometry  # noqa: E402
from fibration_ros.core.kinematics import joint_positions as planner_joints  # noqa: E402
from fibration_ros.core.scenario_file import Scenario, load_scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene, polygon_obstacle  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.search.search_checker import SearchChecker  # noqa: E402
from fibration_ros.core.verify import ArmChecker, verify_trajectory  # noqa: E402
from oracles.independent_checker import check_trajectory, configuration_verdict  # noqa: E402

CHECKER_CROSSING = HERE / "checker_crossing"
FOUND = HERE / "found"


# ==== exact rational referees ===================================================================
def _orient(p, q, r) -> int:
    det = (p[0] - r[0]) * (q[1] - r[1]) - (p[1] - r[1]) * (q[0] - r[0])
    return (det > 0) - (det < 0)


def _on(p, q, r) -> bool:   # p on segment qr given collinear
    return min(q[0], r[0]) <= p[0] <= max(q[0], r[0]) and min(q[1], r[1]) <= p[1] <= max(q[1], r[1])


def exact_touch(ax, ay, bx, by, cx, cy, dx, dy) -> bool:
    """Segments ab and cd share a point, decided in rational arithmetic."""
    a, b, c, d = ((Fraction(float(x)), Fraction(float(y))) for x, y in ((ax, ay), (bx, by), (cx, cy), (dx, dy)))
    if a == b and c == d:
        return a == c
    if a == b:
        return _orient(c, d, a) == 0 and _on(a, c, d)
    if c == d:
        return _orient(a, b, c) == 0 and _on(c, a, b)
    s1, s2, s3, s4 = _orient(c, d, a), _orient(c, d, b), _orient(a, b, c), _orient(a, b, d)
    if s1 * s2 < 0 and s3 * s4 < 0:
        return True
    return ((s1 == 0 and _on(a, c, d)) or (s2 == 0 and _on(b, c, d))
            or (s3 == 0 and _on(c, a, b)) or (s4 == 0 and _on(d, a, b)))


def exact_point_in_polygon(px, py, ring) -> int:
    """+1 strictly inside, 0 on the boundary, -1 outside (rational winding by crossings)."""
    p = (Fraction(px), Fraction(py))
    pts = [(Fraction(x), Fraction(y)) for x, y in ring]
    inside = False
    for i in range(len(pts)):
        q, r = pts[i], pts[(i + 1) % len(pts)]
        if _orient(q, r, p) == 0 and _on(p, q, r):
            return 0
        if (q[1] > p[1]) != (r[1] > p[1]):
            x = q[0] + (p[1] - q[1]) * (r[0] - q[0]) / (r[1] - q[1])
            if p[0] < x:
                inside = not inside
    return 1 if inside else -1


def exact_point_segment_distance_sq(p, q, r) -> Fraction:
    p, q, r = ((Fraction(float(x)), Fraction(float(y))) for x, y in (p, q, r))
    ux, uy = r[0] - q[0], r[1] - q[1]
    wx, wy = p[0] - q[0], p[1] - q[1]
    den = ux * ux + uy * uy
    t = Fraction(0) if den == 0 else min(Fraction(1), max(Fraction(0), (wx * ux + wy * uy) / den))
    ex, ey = wx - t * ux, wy - t * uy
    return ex * ex + ey * ey


# ==== part 1: the box-filtered touch test =========================================================
def degenerate_pairs(rng, count: int) -> np.ndarray:
    """(count, 8) ax ay bx by cx cy dx dy, of mixed degenerate kinds."""
    kinds = rng.integers(0, 7, count)
    out = np.empty((count, 8))
    grid = rng.integers(-3, 4, (count, 8)).astype(float)
    # 0: small integer grid (collinear overlaps, shared endpoints, zero length, equal coordinates)
    out[kinds == 0] = grid[kinds == 0]
    # 1: the grid scaled by inexact factors (near-collinear after rounding) and extreme scales
    scales = np.array([0.1, 1e-9, 1e4, 1e-300, 3e-310, 1e150, 1.0 / 3.0, 7e-13])
    pick = scales[rng.integers(0, len(scales), count)]
    out[kinds == 1] = grid[kinds == 1] * pick[kinds == 1, None]
    # 2: collinear on a random line: four parameters, dyadic or decimal
    m = kinds == 2
    k = int(m.sum())
    origin, direction = rng.normal(0, 1, (k, 2)), rng.normal(0, 1, (k, 2))
    direction[rng.random(k) < 0.3] = [1.0, 0.0]
    t = rng.integers(-4, 5, (k, 4)) * np.where(rng.random((k, 1)) < 0.5, 0.25, 0.1)
    pts = origin[:, None] + t[..., None] * direction[:, None]
    out[m] = pts.reshape(k, 8)
    # 3: a link through an edge's vertex c (computed in floating point)
    m = kinds == 3
    k = int(m.sum())
    c, d = rng.normal(0, 1, (k, 2)), rng.normal(0, 1, (k, 2))
    v = rng.normal(0, 1, (k, 2))
    u, w = rng.uniform(0, 1, (k, 1)), rng.uniform(0, 1, (k, 1))
    out[m] = np.hstack([c - u * v, c + w * v, c, d])
    # 4: shared endpoint, one of the four (exact copies)
    m = kinds == 4
    k = int(m.sum())
    base = rng.normal(0, 1, (k, 8))
    which = rng.integers(0, 4, k)
    src = np.where(which[:, None] < 2, base[:, 0:2], base[:, 2:4])
    base[:, 4:6] = np.where((which % 2 == 0)[:, None], src, base[:, 4:6])
    base[:, 6:8] = np.where((which % 2 == 1)[:, None], src, base[:, 6:8])
    out[m] = base
    # 5: boxes meeting exactly at a boundary: max(ax, bx) == min(cx, dx) (and y likewise, or not)
    m = kinds == 5
    k = int(m.sum())
    base = rng.normal(0, 1, (k, 8))
    edge = np.maximum(base[:, 0], base[:, 2])
    base[:, 4] = edge
    base[:, 6] = edge + np.abs(base[:, 6]) * (rng.random(k) < 0.5)
    flip = rng.random(k) < 0.5
    ey = np.maximum(base[:, 1], base[:, 3])
    base[flip, 5] = ey[flip]
    out[m] = base
    # 6: zero-length segments on / beside the other segment
    m = kinds == 6
    k = int(m.sum())
    a, b = rng.normal(0, 1, (k, 2)), rng.normal(0, 1, (k, 2))
    s = rng.integers(0, 5, (k, 1)) / 4.0
    p = a + s * (b - a)
    off = rng.random(k) < 0.3
    p[off] += rng.normal(0, 1e-9, (int(off.sum()), 2))
    swap = rng.random(k) < 0.5
    seg = np.where(swap[:, None], np.hstack([p, p, a, b]), np.hstack([a, b, p, p]))
    out[m] = seg
    return out


def attack_touch(rng, count: int, exact_count: int, counts) -> list[str]:
    wrong = []
    pairs = degenerate_pairs(rng, count)
    cols = [pairs[:, i] for i in range(8)]
    filtered = geometry._segments_touch_where_boxes_meet(*cols)
    every = geometry._segments_touch(*cols)
    counts["touch_pairs"] += count
    counts["touch_true"] += int(every.sum())
    bad = np.nonzero(filtered != every)[0]
    counts["touch_differs_from_all_pairs"] += len(bad)
    for i in bad[:3]:
        wrong.append(f"box-filtered touch {filtered[i]} vs all pairs {every[i]} for {pairs[i].tolist()}")
    # exact referee on a subsample
    for i in rng.choice(count, min(exact_count, count), replace=False):
        counts["touch_exact_checked"] += 1
        truth = exact_touch(*pairs[i])
        if truth and not filtered[i]:   # a contact missed: the unsafe side
            counts["touch_missed_contact_vs_exact"] += 1
            if float(np.abs(pairs[i]).max()) < 1e-150:
                # products of coordinate differences underflow to 0, taken as an exact 0 (the
                # same in _segments_touch); links are never this small
                counts["touch_missed_contact_subnormal_scale"] += 1
            elif len(wrong) < 6:
                wrong.append(f"touch False but exact True for {pairs[i].tolist()}")
        elif truth != bool(filtered[i]):   # apart called touching (products underflow to an "exact" 0)
            counts["touch_spurious_contact_vs_exact"] += 1
            if float(np.abs(pairs[i]).max()) > 1e-150:
                wrong.append(f"touch True but exact False for {pairs[i].tolist()} (normal-range coordinates)")
    # segment_segment_distance: 0 exactly where touching, the nearest formula elsewhere
    a, b, c, d = pairs[:, 0:2], pairs[:, 2:4], pairs[:, 4:6], pairs[:, 6:8]
    with np.errstate(all="ignore"):
        distance = geometry.segment_segment_distance(a, b, c, d)
        psd = geometry._point_segment_distance_xy
        ax, ay, bx, by, cx, cy, dx, dy = cols
        nearest = np.minimum(np.minimum(psd(ax, ay, cx, cy, dx, dy), psd(bx, by, cx, cy, dx, dy)),
                             np.minimum(psd(cx, cy, ax, ay, bx, by), psd(dx, dy, ax, ay, bx, by)))
    expected = np.where(every, 0.0, nearest)
    same = (distance == expected) | (np.isnan(distance) & np.isnan(expected))
    counts["distance_differs"] += int((~same).sum())
    if not same.all():
        i = int(np.argmin(same))
        wrong.append(f"segment_segment_distance {distance[i]} vs {expected[i]} for {pairs[i].tolist()}")
    # a touching pair has exact distance 0; a pair called apart must truly be apart (checked above)
    return wrong


def attack_broadcast(rng, counts) -> list[str]:
    """(N,1) x (1,E), (N,E), mixed 1-d/0-d and 0-d inputs: same answers as the all-pairs test."""
    wrong = []
    pts = rng.integers(-2, 3, (40, 2)).astype(float)
    seg_a, seg_b = pts[:20], pts[20:]
    edges = rng.integers(-2, 3, (30, 4)).astype(float)
    shapes = {
        "(N,1)x(1,E)": ((seg_a[:, None, 0], seg_a[:, None, 1], seg_b[:, None, 0], seg_b[:, None, 1]),
                        tuple(edges[None, :, k] for k in range(4))),
        "(N,E)x(N,E)": (tuple(np.broadcast_to(v[:, None], (20, 30)).copy() for v in
                              (seg_a[:, 0], seg_a[:, 1], seg_b[:, 0], seg_b[:, 1])),
                        tuple(np.broadcast_to(edges[None, :, k], (20, 30)).copy() for k in range(4))),
        "(N,1)x(E,)": ((seg_a[:, None, 0], seg_a[:, None, 1], seg_b[:, None, 0], seg_b[:, None, 1]),
                       tuple(edges[:, k] for k in range(4))),
        "(N,)x()": ((seg_a[:, 0], seg_a[:, 1], seg_b[:, 0], seg_b[:, 1]), tuple(float(edges[0, k]) for k in range(4))),
    }
    for name, (first, second) in shapes.items():
        counts["broadcast_shapes"] += 1
        try:
            got = geometry._segments_touch_where_boxes_meet(*first, *second)
        except Exception as error:   # noqa: BLE001
            wrong.append(f"{name}: raised {error!r}")
            continue
        want = geometry._segments_touch(*first, *second)
        if got.shape != np.shape(want) or not np.array_equal(got, want):
            wrong.append(f"{name}: differs from the all-pairs test")
    # 0-d: a single pair of segments as scalars (the all-pairs test takes it)
    counts["broadcast_shapes"] += 1
    try:
        got = geometry._segments_touch_where_boxes_meet(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0)
        if bool(got) != bool(geometry._segments_touch(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0)):
            wrong.append("0-d: differs from the all-pairs test")
    except Exception as error:   # noqa: BLE001
        wrong.append(f"0-d scalars: raised {type(error).__name__}: {error} (the all-pairs test answers)")
    return wrong


def _all_pairs_touch(*values):
    return geometry._segments_touch(*np.broadcast_arrays(*values))


def attack_clearance_identity(rng, scenes: int, counts) -> list[str]:
    """ObstacleGeometry.segment_clearance with the box-filtered test vs with the all-pairs test
    (bit-identical), on links through vertices, along edges, zero-length, from vertices."""
    wrong = []
    for s in range(scenes):
        polygons = []
        for _ in range(rng.integers(1, 4)):
            if rng.random() < 0.5:
                ring = rng.integers(-3, 4, (4, 2)).astype(float) * rng.choice([0.25, 0.1, 1.0])
            else:
                angle = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 8)))
                ring = rng.normal(0, 1, 2) + np.c_[np.cos(angle), np.sin(angle)] * rng.uniform(0.05, 1.0)
            try:
                polygons.append(polygon_obstacle(ring.tolist()))
            except Exception:   # noqa: BLE001
                continue
        if not polygons:
            continue
        compiled = ObstacleGeometry(tuple(polygons), float(rng.choice([0.0, 0.0, 0.01])))
        verts = np.vstack([np.asarray(p.shell) for p in polygons])
        m = 400
        i, j = rng.integers(0, len(verts), m), rng.integers(0, len(verts), m)
        t = rng.choice([-0.5, 0.0, 0.5, 1.0, 1.5], (m, 1))
        a = verts[i] + t * (verts[j] - verts[i])
        b = np.where(rng.random((m, 1)) < 0.15, a, verts[j] + rng.choice([0.0, 0.25, -0.25], (m, 1)) * (verts[j] - verts[i]))
        a[: m // 4] = rng.normal(0, 1.5, (m // 4, 2))
        counts["clearance_links"] += m
        got = compiled.segment_clearance(a, b)
        saved = geometry._segments_touch_where_boxes_meet
        geometry._segments_touch_where_boxes_meet = _all_pairs_touch
        try:
            want = compiled.segment_clearance(a, b)
        finally:
            geometry._segments_touch_where_boxes_meet = saved
        if not np.array_equal(got, want):
            k = int(np.argmax(got != want))
            wrong.append(f"segment_clearance differs: {got[k]} vs {want[k]} for {a[k].tolist()}-{b[k].tolist()}")
            counts["clearance_differs"] += 1
        # exact referee for the links called touching (0 with grow 0): they must truly meet
        if compiled.grow == 0:
            for k in np.nonzero(got == 0)[0][:20]:
                counts["clearance_zero_exact_checked"] += 1
                meets = any(exact_point_in_polygon(*a[k], p.shell) >= 0 or
                            any(exact_touch(*a[k], *b[k], *p.shell[e], *p.shell[(e + 1) % len(p.shell)])
                                for e in range(len(p.shell))) for p in polygons)
                if not meets:
                    counts["clearance_zero_but_apart"] += 1   # conservative (a free link called touching)
    return wrong


# ==== part 2: the search checker's inside test =====================================================
def crossing_case(rng):
    """A triangle with a long edge passing within ~1e-12 m of the base (exact rational side known),
    and a 2R start whose link 1 points away from it: (scene, start, exact signed distance)."""
    x1, y1 = -1e4 + rng.uniform(0, 5), -1e4 + rng.uniform(0, 5)
    y2 = 1e4 - rng.uniform(0, 5)
    x2 = x1 + (0 - x1) * (y2 - y1) / (0 - y1)
    x2 = float(min(x2, 1e4))
    x2 = x2 + int(rng.integers(-8, 9)) * float(np.spacing(x2))
    if x2 > 1e4:
        return None
    X1, Y1, X2, Y2 = map(Fraction, (x1, y1, x2, y2))
    cross = (X2 - X1) * (0 - Y1) - (Y2 - Y1) * (0 - X1)   # > 0: the base left of the edge (outside)
    distance = float(cross) / math.hypot(x2 - x1, y2 - y1)
    try:
        polygon = polygon_obstacle([(x1, y1), (1e4, -1e4), (x2, y2)], name="huge_triangle")
    except Exception:   # noqa: BLE001
        return None
    return Scene(Arm((1.0, 0.8)), (polygon,)), np.array([3 * math.pi / 4, 0.3]), distance


def attack_crossing(rng, count: int, counts, out=None) -> list[str]:
    """A start whose exact clearance exceeds the independent checker's 1e-12 m rounding band must
    not get the start-collision certificate from the planner's validity clearances (that is a
    wrong infeasible); within the positions' rounding_bound it may be called not certainly free
    (an unknown answer, counted). The search checker may: it only steers the search; its
    misses are counted."""
    wrong = []
    for _ in range(count):
        made = crossing_case(rng)
        if made is None:
            continue
        scene, start, distance = made
        counts["crossing_cases"] += 1
        search = SearchChecker(scene).link_clearances(start)[0]
        checker = FibrationPlanner(scene).validity
        validity = checker.link_clearances(start)[0]
        if (search[0] <= 0) != (validity[0] <= 0):
            counts["crossing_search_vs_validity_differ"] += 1
        if distance <= 0:
            continue
        if search[0] <= 0:
            counts["crossing_search_checker_calls_free_start_colliding"] += 1
        if validity[0] <= 0:   # not certainly free: within the positions' rounding (answered unknown)
            counts["crossing_free_start_not_certainly_free"] += 1
        if check_start(checker.link_contacts(start)[0], checker.float_clearances(start)[0]) is not None:
            counts["crossing_free_start_called_colliding"] += 1
            verdict = configuration_verdict(scene, start)
            if distance > 1e-12 and verdict == "free":
                counts["crossing_WRONG_start_in_collision"] += 1
                if len(wrong) < 3:
                    wrong.append(f"the planner's validity calls a start colliding whose exact clearance is "
                                 f"{distance:.3g} m (independent verdict: {verdict}); polygon "
                                 f"{scene.obstacles[0].shell}")
    return wrong


# ==== part 3: verify_trajectory's bounding-circle lower bounds =====================================
def _links_of(lengths, q):
    p = planner_joints(np.asarray(lengths, dtype=float), np.asarray(q, dtype=float))
    return p[..., :-1, :], p[..., 1:, :]


def random_walk(rng, n, points):
    start = rng.uniform(-np.pi, np.pi, n)
    steps = rng.normal(0, 0.12, (points - 1, n)) * (rng.random((points - 1, 1)) < 0.9)
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


def _swept_lines(lengths, positions, per_step=12):
    t = np.linspace(0, 1, per_step, endpoint=False)
    dense = (positions[:-1, None] + t[None, :, None] * np.diff(positions, axis=0)[:, None]).reshape(-1, positions.shape[1])
    dense = np.vstack([dense, positions[-1:]])
    a, b = _links_of(lengths, dense)
    return shapely.MultiLineString([[tuple(x), tuple(y)] for x, y in zip(a.reshape(-1, 2), b.reshape(-1, 2))])


def verify_obstacle(rng, kind, lengths, positions, radius):
    """A polygon placed against the motion: ``kind`` graze/sliver/long/far_vertex/vertex_on_path."""
    total = float(np.sum(lengths))
    swept = _swept_lines(lengths, positions)
    if kind == "long":   # a long thin sliver (bounding circle radius ~ its half length, centre far)
        angle = rng.uniform(0, np.pi)
        centre = rng.normal(0, total, 2)
        half, width = rng.uniform(2, 50) * total, 10 ** rng.uniform(-4, -1)
        u = np.array([math.cos(angle), math.sin(angle)])
        v = np.array([-u[1], u[0]])
        shell = [centre - half * u - width * v, centre + half * u - width * v, centre + half * u + width * v,
                 centre - half * u + width * v]
    elif kind == "far_vertex":   # a triangle with one vertex far away (large circle, near edge)
        near = rng.normal(0, total, 2)
        far = near + rng.normal(0, 1, 2) / 1e-9
        far = np.clip(far, -9e3, 9e3)
        shell = [near, near + rng.normal(0, 0.3, 2), far]
    elif kind == "sliver":   # a thin sliver crossing the swept region
        p = np.asarray(swept.geoms[int(rng.integers(len(swept.geoms)))].coords)[1]
        angle = rng.uniform(0, np.pi)
        u = np.array([math.cos(angle), math.sin(angle)])
        v = np.array([-u[1], u[0]]) * 10 ** rng.uniform(-7, -3)
        length = rng.uniform(0.2, 3.0)
        shell = [p - length * u, p + length * u + v, p + length * u - v * 0.5]
    else:   # graze / vertex_on_path: a star polygon translated to a gap from the swept links
        centre = rng.normal(0, 0.8 * total, 2)
        k = int(rng.integers(3, 9))
        angle = np.sort(rng.uniform(0, 2 * np.pi, k))
        r = rng.uniform(0.05, 0.6, k) * (10 ** rng.uniform(0, 1.5) if rng.random() < 0.3 else 1.0)
        shell = centre + np.c_[np.cos(angle), np.sin(angle)] * r[:, None]
        try:
            poly = shapely.Polygon(shell)
            if not poly.is_valid:
                return None
            line = shapely.shortest_line(poly, swept)
            (px, py), (sx, sy) = line.coords
        except Exception:   # noqa: BLE001
            return None
        gap = radius + (10 ** rng.uniform(-12, -3) if kind == "graze" else 0.0)
        delta = np.array([sx - px, sy - py])
        norm = float(np.hypot(*delta))
        if norm == 0:
            return None
        shell = shell + delta * (1 - gap / norm) if norm > gap else shell - delta / norm * (gap - norm)
    try:
        return polygon_obstacle([tuple(map(float, p)) for p in shell], name=kind)
    except Exception:   # noqa: BLE001
        return None


VERIFY_KINDS = ("graze", "vertex_on_path", "sliver", "long", "far_vertex")


class _Slow(TimeoutError):
    pass


def _limited(seconds, what, counts, fn, *args):
    """fn(*args) with a wall-clock limit: a case over it is counted as ``timeout_<what>`` and
    skipped (the independent checker bisects a 1e-12 m graze for long). The call runs in a
    forked child that is killed at the limit: a signal cannot interrupt one long GEOS call,
    and a referee stuck in one hung the whole test run (a case timing decides reaches it)."""
    import multiprocessing

    began = time.perf_counter()
    receive, send = multiprocessing.Pipe(duplex=False)

    def run():
        try:
            send.send((True, fn(*args)))
        except BaseException as error:   # noqa: BLE001 -- re-raised in the parent
            send.send((False, error))

    child = multiprocessing.get_context("fork").Process(target=run, daemon=True)
    child.start()
    send.close()
    try:
        if not receive.poll(seconds):
            counts[f"timeout_{what}"] += 1
            raise _Slow(what)
        ok, value = receive.recv()
    finally:
        child.kill()
        child.join()
        receive.close()
        counts[f"seconds_{what}"] += round(time.perf_counter() - began, 3)
    if not ok:
        raise value
    return value


def _exact_verify(scene, positions):
    saved = verify.VERIFY_EXACT_WITHIN
    verify.VERIFY_EXACT_WITHIN = math.inf
    try:
        return verify_trajectory(scene, positions)
    finally:
        verify.VERIFY_EXACT_WITHIN = saved


def attack_verify(rng, count: int, counts, out=None, seconds: float = 4.0) -> list[str]:
    wrong = []
    for case in range(count):
        n = int(rng.integers(2, 6))
        lengths = tuple(float(v) for v in rng.uniform(0.3, 1.2, n))
        radius = float(rng.choice([0.0, 0.0, 0.02, 0.1]))
        positions = random_walk(rng, n, int(rng.integers(2, 12)))
        kinds = rng.choice(VERIFY_KINDS, int(rng.integers(1, 4)))
        obstacles = [o for o in (verify_obstacle(rng, str(k), lengths, positions, radius) for k in kinds) if o]
        if rng.random() < 0.3:
            obstacles.append(Circle(tuple(map(float, rng.normal(0, 1, 2))), float(rng.uniform(0.05, 0.4))))
        if not obstacles:
            continue
        scene = Scene(Arm(lengths, link_radius=radius), tuple(obstacles))
        tip = planner_joints(np.asarray(lengths), positions[-1])[-1]
        query = Query(tuple(map(float, positions[0])), tuple(map(float, tip)), 0.01)
        counts["verify_cases"] += 1
        for k in kinds:
            counts[f"verify_kind_{k}"] += 1
        try:
            verdict = _limited(seconds, "verify", counts, verify_trajectory, scene, positions)
            exact = _limited(seconds, "exact_verify", counts, _exact_verify, scene, positions)
            referee = _limited(seconds, "referee", counts, check_trajectory, scene, query, positions)
        except TimeoutError:
            continue
        counts[f"verify_{'ok' if verdict.ok else 'not_ok'}"] += 1
        counts[f"referee_{'ok' if referee.ok else 'not_ok'}"] += 1
        if verdict.ok and not referee.ok and "grazes" not in referee.detail:
            counts["verify_WRONG_ok"] += 1
            wrong.append(f"verify ok but the independent checker: {referee.detail}")
            if out is not None:
                harness.record_wrong(out, f"core_verify_{case}", wrong[-1], counts, Scenario(f"core_verify_{case}", scene, query), positions)
        elif verdict.ok and not referee.ok:
            counts["verify_ok_referee_graze"] += 1   # below the referee's resolution; looked at per link below
        if verdict.ok and not exact.ok:
            counts["verify_ok_but_exact_not"] += 1   # lower bounds may only lose certifications
            wrong.append(f"bounded verify ok but exact verify not ({exact.detail})")
        if not verdict.ok and exact.ok:
            counts["conservative_bound_only"] += 1
        if not verdict.ok and referee.ok:
            counts["conservative_vs_referee"] += 1
        # min_clearance: a lower bound always; exact (= the exact-everywhere one) when below 0.3 m
        if verdict.min_clearance > exact.min_clearance + 1e-15:
            counts["min_clearance_above_exact"] += 1
            wrong.append(f"min_clearance {verdict.min_clearance} above the exact {exact.min_clearance}")
        elif verdict.min_clearance < verify.VERIFY_EXACT_WITHIN and verdict.min_clearance != exact.min_clearance:
            counts["min_clearance_below_0.3_not_exact"] += 1
    return wrong


# ==== part 4: deferred / eager updates, plans and replans vs a fresh planner ======================
def attack_updates(seeds, counts, budget=0.4, steps=5, out=None) -> list[str]:
    from adversarial import attack
    from adversarial import run_updates
    from fibration_ros.planner import FibrationPlanner
    wrong = []
    for seed in seeds:
        made = attack.update_sequence(seed, int(2 + seed % 3), steps)
        if made is None:
            continue
        scenario, sets = made
        rng = np.random.default_rng(10_000 + seed)
        arm, query = scenario.scene.arm, scenario.query
        updated = FibrationPlanner(scenario.scene, run_updates.SMALL)
        first = updated.plan(query, time_budget=budget)
        previous = first.trajectory.positions if first.trajectory is not None else None
        previous_set = scenario.scene.obstacles
        counts["update_sequences"] += 1
        for step, obstacles in enumerate(sets):
            deferred = bool(rng.random() < 0.6)
            counts[f"update_{'deferred' if deferred else 'eager'}"] += 1
            touched = updated.update_obstacles(obstacles, defer_stages=deferred)
            if deferred and touched and touched != {"stages": "deferred"}:
                wrong.append(f"a deferred update returned {touched}")
            scene = Scene(arm, obstacles)
            here = Scenario(f"{scenario.name}_s{step}", scene, query)
            fresh = FibrationPlanner(scene, run_updates.SMALL)
            # a replan (repair, needs no stage) or a plan on the updated planner, a plan on the fresh one
            if previous is not None and rng.random() < 0.6:
                counts["replans"] += 1
                mine = updated.replan(query, previous, time_budget=budget, previous_obstacles=previous_set)
                counts[f"replan_repair_{mine.stats.get('repair', {}).get('outcome', 'repaired')}"] += 1
            else:
                mine = updated.plan(query, time_budget=budget)
            theirs = fresh.plan(query, time_budget=budget)
            counts[f"pair_{mine.status.value}_{theirs.status.value}"] += 1
            for who, result, other in (("updated", mine, theirs), ("fresh", theirs, mine)):
                witness = None
                if other.status.value == "feasible" and attack.check_feasible(here, other) is None:
                    witness = other.trajectory.positions
                problem = attack.referee(here, result, counts, witness=witness, oracle_cells=run_updates.ORACLE_CELLS,
                                         witness_budget=0.0 if witness is not None else budget)
                if problem:
                    wrong.append(f"{here.name} {who}: {problem}")
                    if out is not None:
                        harness.record_wrong(out, f"core_{here.name}_{who}", problem, counts, here, witness)
            if mine.status.value == "feasible":
                previous, previous_set = mine.trajectory.positions, obstacles
            # now the stages: a deferred update catches up here; must equal the fresh planner's
            if rng.random() < 0.7:
                counts["stage_comparisons"] += 1
                difference = run_updates.stage_difference(updated, fresh, query.start)
                if difference:
                    wrong.append(f"{here.name}: {difference}")
    return wrong


# ==== part 5: replans of cut trajectories ==========================================================
def attack_replan(seeds, counts, budget=1.0, out=None) -> list[str]:
    from adversarial import attack
    from fibration_ros.planner import FibrationPlanner
    wrong = []
    for seed in seeds:
        rng = np.random.default_rng(20_000 + seed)
        n = int(2 + seed % 4)
        scenario = harness.random_scene(seed, n)
        if scenario is None:
            continue
        planner = FibrationPlanner(scenario.scene)
        first = planner.plan(scenario.query, time_budget=budget * 2)
        if first.status.value != "feasible":
            continue
        path = np.asarray(first.trajectory.positions)
        lengths = scenario.scene.arm.link_lengths
        # a cutting obstacle: a small circle or square on a link at a middle point of the path
        k = int(rng.integers(len(path) // 5, max(len(path) // 5 + 1, 4 * len(path) // 5)))
        a, b = _links_of(lengths, path[k])
        link = int(rng.integers(1, n))
        point = a[link] + rng.uniform(0.2, 0.9) * (b[link] - a[link])
        size = float(10 ** rng.uniform(-2.3, -0.8))
        if rng.random() < 0.5:
            new = Circle(tuple(map(float, point)), size, "cut")
        else:
            angle = rng.uniform(0, np.pi / 2)
            corners = [(math.cos(angle + j * np.pi / 2), math.sin(angle + j * np.pi / 2)) for j in range(4)]
            new = polygon_obstacle([tuple(map(float, point + size * np.array(c))) for c in corners], name="cut")
        obstacles = scenario.scene.obstacles + (new,)
        scene = Scene(scenario.scene.arm, obstacles)
        if configuration_verdict(scene, scenario.query.start) != "free":
            continue
        here = Scenario(f"replan_{seed}", scene, scenario.query)
        planner.update_obstacles(obstacles, defer_stages=bool(rng.random() < 0.7))
        counts["replan_cases"] += 1
        result = planner.replan(scenario.query, path, time_budget=budget, previous_obstacles=scenario.scene.obstacles)
        counts[f"replan_repair_{result.stats.get('repair', {}).get('outcome', 'repaired')}"] += 1
        problem = attack.referee(here, result, counts, oracle_cells={2: 120, 3: 40}, witness_budget=budget)
        if problem:
            wrong.append(f"{here.name}: {problem}")
            if out is not None:
                harness.record_wrong(out, here.name, problem, counts, here)
    return wrong


# ==== reproducers ==================================================================================
def repro_crossing(path=CHECKER_CROSSING / "search_checker_crossing_2r.yaml", budget=5.0):
    """(wrong or None, answer): the start is free (exact rational distance > 1e-12 m and the
    independent checker's verdict), so "infeasible: start in collision" is wrong; the one-point
    trajectory [start] reaches the goal (its own tip) and passes the independent checker."""
    from fibration_ros.planner import FibrationPlanner
    scenario = load_scenario(path)
    start = np.asarray(scenario.query.start)
    witness = check_trajectory(scenario.scene, scenario.query, start[None])
    verdict = configuration_verdict(scenario.scene, start)
    shell = scenario.scene.obstacles[0].shell
    inside = exact_point_in_polygon(0.0, 0.0, shell)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    if result.status.value == "infeasible" and witness.ok and verdict == "free" and inside < 0:
        return (f"infeasible ({result.certificate.reason.value}) but the start is free: exact base "
                f"point-in-polygon {inside}, independent verdict {verdict}, one-point witness ok"), result
    return None, result


PARTS = ("geometry", "crossing", "verify", "updates", "replan", "repro")


def main(argv=None):
    import argparse
    parser = argparse.ArgumentParser()
    parser.add_argument("--scale", type=float, default=1.0, help="multiplies every part's case count")
    parser.add_argument("--only", default=",".join(PARTS))
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args(argv)
    FOUND.mkdir(exist_ok=True)
    rng = np.random.default_rng(args.seed)
    total = collections.Counter()
    all_wrong = []
    for part in args.only.split(","):
        counts = collections.Counter()
        began = time.perf_counter()
        s = args.scale
        if part == "geometry":
            wrong = []
            for _ in range(max(1, int(10 * s))):
                wrong += attack_touch(rng, 200_000, 5_000, counts)
            wrong += attack_broadcast(rng, counts)
            wrong += attack_clearance_identity(rng, max(1, int(200 * s)), counts)
        elif part == "crossing":
            wrong = attack_crossing(rng, max(1, int(20_000 * s)), counts)
        elif part == "verify":
            wrong = attack_verify(rng, max(1, int(1500 * s)), counts, FOUND)
        elif part == "updates":
            wrong = attack_updates(range(args.seed * 1000, args.seed * 1000 + max(1, int(30 * s))), counts, out=FOUND)
        elif part == "replan":
            wrong = attack_replan(range(args.seed * 1000, args.seed * 1000 + max(1, int(40 * s))), counts, out=FOUND)
        elif part == "repro":
            problem, result = repro_crossing()
            counts["repro_cases"] += 1
            wrong = [f"checker_crossing/search_checker_crossing_2r.yaml: {problem}"] if problem else []
        else:
            raise SystemExit(f"unknown part {part}")
        harness.report_part(part, wrong, counts, began)
        all_wrong += wrong
        total.update({k: v for k, v in counts.items() if k != "seconds"})
    print(f"TOTAL wrong answers: {len(all_wrong)}")
    return all_wrong


if __name__ == "__main__":
    main()
