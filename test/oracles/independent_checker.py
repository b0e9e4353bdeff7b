"""Independent trajectory checker: the referee every planner's answer must pass.

Written from the scenario contract (../shared/scenarios/README.md) alone. It deliberately imports
nothing from the planner except the scene data classes, so a bug shared by planner and checker
needs two independent mistakes.

What it certifies, for a list of joint vectors ``positions`` (T x n):
- the first point is the query's start (to 1e-9 per joint);
- consecutive points differ by less than pi in every joint (an unwrapped path: a 2*pi jump would
  mean the straight joint-space motion is not the motion the planner meant);
- the tip of the final configuration is within the goal tolerance of the goal;
- the straight joint-space motion between consecutive points is collision-free.

The motion test is dense interpolation with exact geometry plus conservative advancement, so a
pass is a proof rather than a sample. Moving joint i by dq moves every point beyond it by at most
|dq| * R_i, where R_i is the chain length from joint i to the tip; along a straight joint-space
step every arm point therefore moves at most D = sum_i |dq_i| R_i. Samples are placed so that
consecutive ones are at most ``max_point_step`` apart in that bound. Each link's clearance
(distance from the thickened link to the closed obstacles) is 1-Lipschitz in that link's
displacement, and a point of link k moves at most D_k = sum_{i<=k} |dq_i| R_ik, R_ik the chain
length from joint i to the end of link k; so the motion between two samples is free whenever,
for every link, c_a + c_b > d_k, the link's clearances at the samples and its bound between
them (a link that does not move keeps its clearance, however small: a base link in a hair-wide
slot while the distal joints turn). Pairs that fail this are bisected until they pass, a sample
collides, or the gap falls below ``min_point_step`` (a graze that close counts as contact:
obstacles are closed sets; the default, 1e-13 m, is below the planner's own floor, so a motion
leaving a start 1e-9 from an obstacle can be certified).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from fibration_ros.core.scene import Circle, PolygonObstacle, Query, Scene

START_TOLERANCE = 1e-9


@dataclass(frozen=True)
class CheckReport:
    ok: bool
    detail: str
    min_clearance: float  # smallest sampled clearance (metres, thick links); -inf if not reached

    def __bool__(self) -> bool:
        return self.ok


def joint_positions(link_lengths, q) -> np.ndarray:
    """(..., n) relative joint angles -> (..., n+1, 2) joint points, base at the origin."""
    q = np.asarray(q, dtype=float)
    lengths = np.asarray(link_lengths, dtype=float)
    absolute = np.cumsum(q, axis=-1)
    steps = np.stack([np.cos(absolute), np.sin(absolute)], axis=-1) * lengths[:, None]
    points = np.cumsum(steps, axis=-2)
    base = np.zeros(points.shape[:-2] + (1, 2))
    return np.concatenate([base, points], axis=-2)


def _point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each of C points (C, 2) to each of S segments (S, 2) -> (S, C)."""
    ab = b - a
    length2 = np.einsum("sd,sd->s", ab, ab)
    ap = points[None, :, :] - a[:, None, :]
    t = np.einsum("scd,sd->sc", ap, ab) / np.where(length2 > 0, length2, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    closest = a[:, None, :] + t[..., None] * ab[:, None, :]
    return np.linalg.norm(points[None, :, :] - closest, axis=-1)


class Clearance:
    """Clearance of whole configurations: min over links and obstacles of distance - link_radius."""

    def __init__(self, scene: Scene):
        self.lengths = np.asarray(scene.arm.link_lengths, dtype=float)
        self.radius = float(scene.arm.link_radius)
        circles = [o for o in scene.obstacles if isinstance(o, Circle)]
        self.centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.circle_radii = np.array([c.radius for c in circles], dtype=float)
        polygons = [o for o in scene.obstacles if isinstance(o, PolygonObstacle)]
        self.polygons = np.array([shapely.Polygon(p.shell, p.holes) for p in polygons], dtype=object)
        for polygon in self.polygons:
            shapely.prepare(polygon)

    def of(self, configurations: np.ndarray, chunk: int = 4096) -> np.ndarray:
        """(K, n) configurations -> (K,) clearances."""
        return self.of_links(configurations, chunk).min(axis=1)

    def of_links(self, configurations: np.ndarray, chunk: int = 4096) -> np.ndarray:
        """(K, n) configurations -> (K, n) clearance of each link."""
        out = np.empty(np.shape(configurations))
        for begin in range(0, len(configurations), chunk):
            out[begin:begin + chunk] = self._of_links(configurations[begin:begin + chunk])
        return out

    def _of_links(self, configurations: np.ndarray) -> np.ndarray:
        k, n = configurations.shape
        joints = joint_positions(self.lengths, configurations)
        a = joints[:, :-1].reshape(-1, 2)
        b = joints[:, 1:].reshape(-1, 2)
        distance = np.full(k * n, np.inf)
        if len(self.circle_radii):
            to_circles = _point_segment_distance(self.centers, a, b) - self.circle_radii[None, :]
            distance = np.minimum(distance, to_circles.min(axis=1))
        if len(self.polygons):
            segments = shapely.linestrings(np.stack([a, b], axis=1))
            # shapely's distance is 0 for a segment inside or touching the closed polygon, and
            # measures to the hole's boundary for a segment inside a hole: exactly the contract.
            to_polygons = shapely.distance(segments[:, None], self.polygons[None, :])
            distance = np.minimum(distance, to_polygons.min(axis=1))
        return distance.reshape(k, n) - self.radius


def _fail(detail: str, clearance: float = -math.inf) -> CheckReport:
    return CheckReport(False, detail, clearance)


def _goal_miss(arm, query: Query, last: np.ndarray) -> str | None:
    """Why the last point misses the goal (None when it meets it): every joint within the joint
    tolerance (the short way round on continuous joints) for a joint goal; the tip within the
    tolerance, and for a pose goal the last link's absolute angle too."""
    if query.kind == "joints":
        difference = last - np.asarray(query.goal_joints, dtype=float)
        wrapped = (difference + math.pi) % (2 * math.pi) - math.pi
        worst = float(np.abs(np.where(np.asarray(arm.limited), difference, wrapped)).max())
        return (None if worst <= query.goal_joint_tolerance else
                f"final configuration is {worst:.4g} rad from the joint goal (tolerance {query.goal_joint_tolerance})")
    tip = joint_positions(arm.link_lengths, last)[-1]
    miss = float(np.hypot(*(tip - np.asarray(query.goal))))
    if miss > query.goal_tolerance:
        return f"final tip is {miss:.4f} m from the goal (tolerance {query.goal_tolerance})"
    if query.kind == "pose":
        turn = abs((float(last.sum()) - query.goal_theta + math.pi) % (2 * math.pi) - math.pi)
        if turn > query.goal_orientation_tolerance:
            return (f"final last-link angle is {turn:.4g} rad from the pose goal's "
                    f"(tolerance {query.goal_orientation_tolerance})")
    return None


def check_trajectory(scene: Scene, query: Query, positions, samples_per_rad: float = 0.0,
                     max_point_step: float = 0.002, min_point_step: float = 1e-13) -> CheckReport:
    """Check a joint-space polyline against the scenario contract; see the module docstring.

    ``samples_per_rad`` optionally adds a floor on the sampling density in plain joint space
    (samples per radian of the largest joint move) on top of the ``max_point_step`` spacing.
    """
    arm = scene.arm
    q = np.asarray(positions, dtype=float)
    if q.ndim != 2 or q.shape[1] != arm.n or len(q) == 0:
        return _fail(f"positions must be a non-empty T x {arm.n} array, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        return _fail("positions contain non-finite values")
    start_error = np.abs(q[0] - np.asarray(query.start)).max()
    if start_error > START_TOLERANCE:
        return _fail(f"first point differs from the start by {start_error:.3g} rad")
    steps = np.diff(q, axis=0)
    if len(steps) and np.abs(steps).max() >= math.pi:
        row, joint = np.unravel_index(np.abs(steps).argmax(), steps.shape)
        return _fail(f"joint {joint + 1} jumps by {steps[row, joint]:.3f} rad between points "
                     f"{row} and {row + 1} (not unwrapped)")
    goal_miss = _goal_miss(arm, query, q[-1])
    if goal_miss:
        return _fail(goal_miss)

    clearance = Clearance(scene)
    if not len(steps):
        value = float(clearance.of(q)[0])
        if value <= 0.0:
            return _fail(f"the only configuration collides: clearance {value:.4g} m", value)
        return CheckReport(True, f"single point, clearance {value:.4f} m", value)
    # R_i: chain length from joint i to the tip, the lever arm bounding how far joint i moves points;
    # R_ik: from joint i to the end of link k (0 for i > k), the same bound for link k's points.
    lengths = np.asarray(arm.link_lengths, dtype=float)
    reach = np.cumsum(lengths[::-1])[::-1]
    link_reach = np.triu(np.cumsum(np.triu(np.tile(lengths, (arm.n, 1))), axis=1))
    sweep = np.abs(steps) @ reach
    link_sweep = np.abs(steps) @ link_reach
    counts = np.ceil(sweep / max_point_step).astype(int)
    if samples_per_rad > 0:
        counts = np.maximum(counts, np.ceil(np.abs(steps).max(axis=1) * samples_per_rad).astype(int))
    counts = np.maximum(counts, 1)

    # Parameters t in [0, 1) along each step, plus the final point.
    segment = np.concatenate([np.repeat(np.arange(len(steps)), counts), [len(steps) - 1]])
    offsets = np.arange(len(segment) - 1) - np.repeat(np.cumsum(counts) - counts, counts)
    local = np.concatenate([offsets / np.repeat(counts, counts), [1.0]])
    samples = q[segment] + local[:, None] * steps[segment]
    values = clearance.of_links(samples)
    min_seen = float(values.min())
    if min_seen <= 0.0:
        at = int(values.min(axis=1).argmin())
        return _fail(f"collision at step {segment[at]} (t = {local[at]:.4f}): clearance "
                     f"{min_seen:.4g} m, configuration {np.round(samples[at], 4).tolist()}", min_seen)

    # Conservative advancement: intervals between neighbouring samples of the same step.
    left_q, right_q = samples[:-1], samples[1:]
    left_c, right_c = values[:-1], values[1:]
    gap = link_sweep[segment[:-1]] / counts[segment[:-1], None]     # (pairs, links)
    which = segment[:-1]
    uncovered = left_c + right_c <= gap
    pending = uncovered.any(axis=1)
    refinements = 0
    while np.any(pending):
        left_q, right_q = left_q[pending], right_q[pending]
        left_c, right_c, gap, which = left_c[pending], right_c[pending], gap[pending], which[pending]
        # the move an uncovered link makes across the pair; the pair fails when one is this short
        move = np.where(uncovered[pending], gap, np.inf).min(axis=1)
        if move.min() < min_point_step:
            at = int(move.argmin())
            link = int(np.argmin(np.where(uncovered[pending][at], gap[at], np.inf)))
            return _fail(f"motion grazes an obstacle in step {which[at]}: link {link + 1}'s clearances "
                         f"{left_c[at, link]:.3g} and {right_c[at, link]:.3g} m do not cover a "
                         f"{gap[at, link]:.3g} m move", min_seen)
        middle_q = 0.5 * (left_q + right_q)
        middle_c = clearance.of_links(middle_q)
        refinements += len(middle_c)
        min_seen = min(min_seen, float(middle_c.min()))
        if middle_c.min() <= 0.0:
            at = int(middle_c.min(axis=1).argmin())
            return _fail(f"collision in step {which[at]}: clearance {middle_c[at].min():.4g} m at "
                         f"configuration {np.round(middle_q[at], 4).tolist()}", min_seen)
        left_q, right_q = np.concatenate([left_q, middle_q]), np.concatenate([middle_q, right_q])
        left_c, right_c = np.concatenate([left_c, middle_c]), np.concatenate([middle_c, right_c])
        gap = np.concatenate([gap, gap]) * 0.5
        which = np.concatenate([which, which])
        uncovered = left_c + right_c <= gap
        pending = uncovered.any(axis=1)
    return CheckReport(True, f"{len(q)} points, {len(samples) + refinements} configurations "
                             f"checked, min clearance {min_seen:.4f} m, goal met",
                       min_seen)


# ---- oracles for proofs -------------------------------------------------------------------
# The certificates claim facts about the closed obstacles (or the obstacles grown by the link
# radius, or eroded by a cell's motion bound). These oracles measure the same facts from the
# exact scene data: shapely distances on exact polygons and line segments (no offset polygons),
# closed-form distances for circles.

def _exact_polygons(scene_or_obstacles) -> list:
    obstacles = getattr(scene_or_obstacles, "obstacles", scene_or_obstacles)
    return [shapely.Polygon(o.shell, o.holes) for o in obstacles if isinstance(o, PolygonObstacle)]


def _exact_circles(scene_or_obstacles) -> tuple[np.ndarray, np.ndarray]:
    obstacles = getattr(scene_or_obstacles, "obstacles", scene_or_obstacles)
    circles = [o for o in obstacles if isinstance(o, Circle)]
    return (np.array([c.center for c in circles], dtype=float).reshape(-1, 2),
            np.array([c.radius for c in circles], dtype=float))


def segment_distances(scene_or_obstacles, a, b) -> np.ndarray:
    """(S,) distance from each segment a[i]-b[i] to the closed obstacles (0 on contact)."""
    a, b = np.asarray(a, dtype=float).reshape(-1, 2), np.asarray(b, dtype=float).reshape(-1, 2)
    distance = np.full(len(a), np.inf)
    centers, radii = _exact_circles(scene_or_obstacles)
    if len(radii):
        distance = np.minimum(distance, (_point_segment_distance(centers, a, b) - radii[None]).min(axis=1))
    polygons = _exact_polygons(scene_or_obstacles)
    if polygons:
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        distance = np.minimum(distance, np.min([shapely.distance(lines, p) for p in polygons], axis=0))
    return np.maximum(distance, 0.0)


def point_signed_distances(scene_or_obstacles, points) -> np.ndarray:
    """(P,) distance to the polygon obstacles outside them, minus the depth (distance to the
    boundary of their union) inside them. Polygons only: depth in a union of disks has no
    closed form here, and the tests that need depth use polygons."""
    if len(_exact_circles(scene_or_obstacles)[1]):
        raise ValueError("signed distances are only measured for polygon obstacles")
    union = shapely.union_all(_exact_polygons(scene_or_obstacles))
    geometry = shapely.points(np.asarray(points, dtype=float).reshape(-1, 2))
    inside = shapely.intersects(union, geometry)
    return np.where(inside, -shapely.distance(union.boundary, geometry), shapely.distance(union, geometry))


def reach_depth(scene_or_obstacles, a, b, depth: float, resolution: float = 1e-4) -> np.ndarray:
    """(S,) bool: may segment a[i]-b[i] hold a point at least ``depth`` inside the polygon
    obstacles? False is a proof that every point is shallower: depth is 1-Lipschitz, so an
    interval of length h around a sample of depth x holds nothing deeper than x + h / 2
    (branch and bound on the segment down to ``resolution`` * depth; True if still undecided)."""
    a, b = np.asarray(a, dtype=float).reshape(-1, 2), np.asarray(b, dtype=float).reshape(-1, 2)
    length = np.linalg.norm(b - a, axis=1)
    answer = np.zeros(len(a), dtype=bool)
    which, t0, t1 = np.arange(len(a)), np.zeros(len(a)), np.ones(len(a))
    while len(which):
        middle = 0.5 * (t0 + t1)
        points = a[which] + middle[:, None] * (b[which] - a[which])
        found = -point_signed_distances(scene_or_obstacles, points)
        reach = 0.5 * (t1 - t0) * length[which]
        answer[which[found >= depth]] = True
        open_ = (found + reach >= depth) & ~answer[which]
        fine = reach <= resolution * depth
        answer[which[open_ & fine]] = True
        keep = open_ & ~fine & ~answer[which]
        which, t0, t1, middle = which[keep], t0[keep], t1[keep], middle[keep]
        which = np.concatenate([which, which])
        t0, t1 = np.concatenate([t0, middle]), np.concatenate([middle, t1])
    return answer


def contact_depth(scene: Scene, q, samples: int = 4001) -> float:
    """How deep the arm at q (float positions) lies in the obstacles: the largest, over links and
    obstacles, of radius + R - centre distance (circles), radius - distance (a polygon the link
    misses), radius + the largest boundary distance of the link's points inside (a polygon it
    meets: dense samples). <= 0: no contact; a touch only: about 0."""
    joints = joint_positions(scene.arm.link_lengths, np.asarray(q, dtype=float))
    a, b = joints[:-1], joints[1:]
    radius = scene.arm.link_radius
    deepest = -np.inf
    centers, radii = _exact_circles(scene)
    if len(radii):
        deepest = max(deepest, float((radius + radii[None] - _point_segment_distance(centers, a, b)).max()))
    t = np.linspace(0.0, 1.0, samples)[:, None]
    for polygon in _exact_polygons(scene):
        for start, end in zip(a, b):
            line = shapely.LineString([start, end])
            distance = shapely.distance(line, polygon)
            if distance > 0:
                deepest = max(deepest, radius - distance)
                continue
            points = start + t * (end - start)
            inside = shapely.contains_xy(polygon, points[:, 0], points[:, 1])
            depth = shapely.distance(shapely.points(points[inside]), polygon.boundary).max() if inside.any() else 0.0
            deepest = max(deepest, radius + float(depth))
    return deepest


def configuration_verdict(scene: Scene, q, rounding: float = 1e-12) -> str:
    """"collides", "free", or "touching" (within ``rounding`` of contact, where the floating-point
    coordinates decide and either answer is right). Thin links meet a polygon iff shapely's
    intersects says so (exact orientation tests); otherwise the distances decide."""
    joints = joint_positions(scene.arm.link_lengths, np.asarray(q, dtype=float))
    a, b = joints[:-1], joints[1:]
    clearance = float(segment_distances(scene, a, b).min()) - scene.arm.link_radius
    if scene.arm.link_radius == 0 and _exact_polygons(scene):
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        if any(shapely.intersects(lines, p).any() for p in _exact_polygons(scene)):
            return "collides"
    if clearance < -rounding:
        return "collides"
    return "free" if clearance > rounding else "touching"


# ---- the motion a controller executes between published points -----------------------------
# joint_trajectory_controller joins consecutive points with the cubic Hermite polynomial of their
# positions and velocities, or the quintic Hermite polynomial when accelerations are given too.
# The check below writes those polynomials from the Hermite conditions (power basis in the time
# since the interval's first point), finds their extremes from the real roots of their
# derivatives, and proves each interval collision-free by conservative advancement: across a
# time step d, joint i moves at most W_i d, W_i the largest |q_i'| on the interval, so a point of
# link k moves at most sum_i W_i R_ik d.

def hermite_polynomials(times, positions, velocities, accelerations=None) -> list[np.ndarray]:
    """Per interpolation (cubic; quintic too when accelerations are given), the power
    coefficients (M, n, degree + 1) of each joint's polynomial in tau = t - t_start."""
    t = np.asarray(times, dtype=float)
    p, v = np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float)
    h = np.diff(t)[:, None]
    p0, p1, v0, v1 = p[:-1], p[1:], v[:-1], v[1:]
    cubic = np.stack([p0, v0, (3 * (p1 - p0) / h - 2 * v0 - v1) / h, (2 * (p0 - p1) / h + v0 + v1) / h ** 2],
                     axis=-1)
    if accelerations is None:
        return [cubic]
    a = np.asarray(accelerations, dtype=float)
    a0, a1 = a[:-1], a[1:]
    # the remainder after the start's Taylor terms, and the end's velocity and acceleration gaps
    d = p1 - p0 - v0 * h - a0 * h * h / 2
    e = v1 - v0 - a0 * h
    f = a1 - a0
    quintic = np.stack([p0, v0, a0 / 2, (10 * d - 4 * e * h + f * h * h / 2) / h ** 3,
                        (-15 * d + 7 * e * h - f * h * h) / h ** 4, (6 * d - 3 * e * h + f * h * h / 2) / h ** 5],
                       axis=-1)
    return [cubic, quintic]


def _derive(coefficients: np.ndarray) -> np.ndarray:
    degree = coefficients.shape[-1] - 1
    return coefficients[..., 1:] * np.arange(1, degree + 1) if degree else np.zeros_like(coefficients)


def _evaluate(coefficients: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """coefficients (..., d + 1) at tau (broadcast over the leading axes), Horner's rule."""
    value = np.zeros(np.broadcast_shapes(coefficients.shape[:-1], np.shape(tau)))
    for k in range(coefficients.shape[-1] - 1, -1, -1):
        value = value * tau + coefficients[..., k]
    return value


def _extremes(coefficients: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lowest, highest) value of each polynomial on [0, h] (coefficients (M, n, d + 1), h (M,)):
    at the ends or at a real root of the derivative inside, from its companion matrix."""
    ends = np.stack([_evaluate(coefficients, 0.0), _evaluate(coefficients, h[:, None])], axis=-1)
    low, high = ends.min(axis=-1), ends.max(axis=-1)
    slope = _derive(coefficients)
    degree = slope.shape[-1] - 1
    if degree < 1:
        return low, high
    lead = slope[..., -1]
    safe = np.where(np.abs(lead) > 0, lead, 1.0)
    companion = np.zeros(slope.shape[:-1] + (degree, degree))
    companion[..., 0, :] = -slope[..., -2::-1] / safe[..., None]
    companion[..., np.arange(1, degree), np.arange(degree - 1)] = 1.0
    roots = np.linalg.eigvals(companion)
    real = (np.abs(roots.imag) <= 1e-9 * (1 + np.abs(roots.real))) & (np.abs(lead) > 0)[..., None]
    tau = np.clip(roots.real, 0.0, h[:, None, None])
    inside = real & (roots.real > 0) & (roots.real < h[:, None, None])
    values = _evaluate(coefficients[..., None, :], tau)
    low = np.minimum(low, np.where(inside, values, np.inf).min(axis=-1))
    high = np.maximum(high, np.where(inside, values, -np.inf).max(axis=-1))
    if degree >= 1 and (np.abs(lead) == 0).any():   # a lower degree than written: sample densely
        grid = np.linspace(0.0, 1.0, 257)[None, None, :] * h[:, None, None]
        dense = _evaluate(coefficients[..., None, :], grid)
        flat = np.abs(lead) == 0
        low = np.where(flat, np.minimum(low, dense.min(axis=-1)), low)
        high = np.where(flat, np.maximum(high, dense.max(axis=-1)), high)
    return low, high


def interpolation_extremes(times, positions, velocities, accelerations=None) -> dict[str, np.ndarray]:
    """Per joint, over every interval and both interpolations: the lowest and highest position,
    and the largest |velocity|, |acceleration| and |jerk|."""
    h = np.diff(np.asarray(times, dtype=float))
    out = {"lowest": np.inf, "highest": -np.inf, "velocity": 0.0, "acceleration": 0.0, "jerk": 0.0}
    for polynomial in hermite_polynomials(times, positions, velocities, accelerations):
        low, high = _extremes(polynomial, h)
        out["lowest"] = np.minimum(out["lowest"], low.min(axis=0))
        out["highest"] = np.maximum(out["highest"], high.max(axis=0))
        rate = polynomial
        for name in ("velocity", "acceleration", "jerk"):
            rate = _derive(rate)
            low, high = _extremes(rate, h)
            out[name] = np.maximum(out[name], np.maximum(-low, high).max(axis=0))
    return out


def check_interpolated(scene: Scene, query: Query, times, positions, velocities, accelerations=None,
                       max_point_step: float = 0.002, min_point_step: float = 1e-13) -> CheckReport:
    """The contract of ``check_trajectory`` for the motion a controller executes: the first
    point is the start, the last meets the goal, times increase, and between consecutive points
    the cubic interpolation (and the quintic one, with accelerations) is collision-free."""
    arm = scene.arm
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)
    if q.ndim != 2 or q.shape[1] != arm.n or not len(q) or t.shape != (len(q),) \
            or np.shape(velocities) != q.shape:
        return _fail(f"times, positions and velocities must be T, T x {arm.n} and T x {arm.n}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(t)) and np.all(np.isfinite(velocities))):
        return _fail("the trajectory holds non-finite values")
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        return _fail("times do not increase strictly")
    start_error = np.abs(q[0] - np.asarray(query.start)).max()
    if start_error > START_TOLERANCE:
        return _fail(f"first point differs from the start by {start_error:.3g} rad")
    goal_miss = _goal_miss(arm, query, q[-1])
    if goal_miss:
        return _fail(goal_miss)
    clearance = Clearance(scene)
    if len(q) == 1:
        value = float(clearance.of(q)[0])
        return CheckReport(value > 0, f"single point, clearance {value:.4f} m", value)
    lengths = np.asarray(arm.link_lengths, dtype=float)
    link_reach = np.triu(np.cumsum(np.triu(np.tile(lengths, (arm.n, 1))), axis=1))
    h = np.diff(t)
    least, checked = np.inf, 0
    for mode, polynomial in zip(("cubic", "quintic"), hermite_polynomials(t, q, velocities, accelerations)):
        low, high = _extremes(_derive(polynomial), h)
        speed = np.maximum(-low, high) * (1 + 1e-9)                     # (M, n) largest |q_i'|
        report, count = _advance_polynomials(clearance, polynomial, h, speed @ link_reach, max_point_step,
                                             min_point_step)
        least, checked = min(least, report.min_clearance), checked + count
        if not report.ok:
            return CheckReport(False, f"{mode} interpolation: {report.detail}", least)
    return CheckReport(True, f"{len(q)} points, cubic and {'quintic' if accelerations is not None else 'no quintic'} "
                             f"interpolation, {checked} configurations checked, min clearance {least:.4f} m, goal met",
                       least)


def _advance_polynomials(clearance: Clearance, polynomial: np.ndarray, h: np.ndarray, rate: np.ndarray,
                         max_point_step: float, min_point_step: float) -> tuple[CheckReport, int]:
    """Conservative advancement over the intervals of one interpolation: samples at most
    ``max_point_step`` of arm motion apart (``rate``: (M, links) link displacement per second),
    pairs whose clearances do not cover the link's move bisected in time."""
    counts = np.maximum(1, np.ceil(rate.max(axis=1) * h / max_point_step)).astype(int)
    interval = np.repeat(np.arange(len(h)), counts)
    share = (np.arange(len(interval)) - np.repeat(np.cumsum(counts) - counts, counts)) / np.repeat(counts, counts)
    left_tau, right_tau = share * h[interval], (share + 1.0 / counts[interval]) * h[interval]

    def configurations(which, tau):
        return _evaluate(polynomial[which], tau[:, None])

    left_c = clearance.of_links(configurations(interval, left_tau))
    right_c = clearance.of_links(configurations(interval, right_tau))
    least, checked = float(min(left_c.min(), right_c.min())), 2 * len(interval)
    if least <= 0:
        return CheckReport(False, f"collision at a sample (clearance {least:.4g} m)", least), checked
    while len(interval):
        move = rate[interval] * (right_tau - left_tau)[:, None]
        uncovered = left_c + right_c <= move
        pending = uncovered.any(axis=1)
        interval, left_tau, right_tau = interval[pending], left_tau[pending], right_tau[pending]
        left_c, right_c, move = left_c[pending], right_c[pending], move[pending]
        if not len(interval):
            break
        if np.where(uncovered[pending], move, np.inf).min() < min_point_step:
            at = int(np.where(uncovered[pending], move, np.inf).min(axis=1).argmin())
            return CheckReport(False, f"the motion grazes an obstacle in interval {interval[at]} near "
                                      f"t + {left_tau[at]:.6f} s", least), checked
        middle_tau = 0.5 * (left_tau + right_tau)
        middle_c = clearance.of_links(configurations(interval, middle_tau))
        checked += len(interval)
        least = min(least, float(middle_c.min()))
        if middle_c.min() <= 0:
            at = int(middle_c.min(axis=1).argmin())
            return CheckReport(False, f"collision in interval {interval[at]} at t + {middle_tau[at]:.6f} s: "
                                      f"clearance {middle_c[at].min():.4g} m", least), checked
        interval = np.concatenate([interval, interval])
        left_tau, right_tau = np.concatenate([left_tau, middle_tau]), np.concatenate([middle_tau, right_tau])
        left_c, right_c = np.concatenate([left_c, middle_c]), np.concatenate([middle_c, right_c])
    return CheckReport(True, "", least), checked
