"""Verification of configurations and straight joint-space motions under continuous motion.

A link whose clearance is c stays collision-free while its points move less than c, and along
the straight motion q(t) = qa + t (qb - qa) a point of link k moves at most D_k |t - s| from where
it was at time s (``link_displacement_bounds``). So an interval [t0, t1] is certified when, for
every link, c_k(t0) + c_k(t1) > D_k (t1 - t0); otherwise it is bisected. All motions are
certified together, one vectorized batch of clearance evaluations per bisection round.

A motion leaving a configuration in near contact (clearance c = 1e-7, a start in a hair-wide
slot) is certified only by intervals about c / D_k long next to that end, far below the floor
that bounds the work elsewhere. Clearance grows with the distance moved away, so the intervals
may grow in proportion to their distance from the end: near an end the floor shrinks with that
distance, a few intervals per halving of the distance, until the links move less than
``MIN_SWEEP`` metres across the interval. Only when the bisection gives up changes; the
certificate per interval is the same.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely

from fibration_ros.core.geometry import DISTANCE_ROUNDING, ObstacleGeometry
from fibration_ros.core.kinematics import joint_positions, link_displacement_bounds, rounding_bound
from fibration_ros.core.obstacle_union import base_distance_bound
from fibration_ros.core.scene import Circle, Scene
from fibration_ros.core.termination import Terminated, TerminationCondition, never

# Intervals shorter than this are not split further: such a motion counts as unverified.
MIN_INTERVAL = 1.0 / 4096
# ... except within MIN_INTERVAL / NEAR_END_SHARE of an end, where the floor is NEAR_END_SHARE
# times the distance to that end: an end with clearance c and a motion whose clearance grows at
# more than about NEAR_END_SHARE / 2 of its bound is certified for c down to about MIN_SWEEP;
# at most ~2 / NEAR_END_SHARE more intervals per halving of the distance to the end.
NEAR_END_SHARE = 1.0 / 8
# (m) nor is an interval across which no link moves this far: clearances that small are not
# resolved (the motion counts as unverified). The independent checker's floor (1e-13 m) lies
# below it, so the referee does not call a motion certified here a graze.
MIN_SWEEP = 1e-12
# obstacles farther than this beyond the arm's reach (m) are left out of the exact geometry
FAR_MARGIN = 0.05
# (m) a trajectory's links farther than this from a polygon's bounding circle get the distance
# to that circle, a lower bound (the safe side); nearer ones, and so every clearance that could
# decide a motion, are exact. The exact distance to every edge costs several times more.
VERIFY_EXACT_WITHIN = 0.3


def far_obstacle_bound(obstacles, reach: float, beyond: float):
    """The obstacles within ``reach + beyond`` of the base, and a lower bound on the distance
    from any point within ``reach`` of the base to the rest (inf when there are none).

    Every arm point lies within the arm's length of the base, so its distance to an obstacle is
    at least the obstacle's distance from the base minus that length (1e-9 m less for rounding):
    a lower bound, the side both uses of clearance are safe on (a positive bound means free; the
    motion test c(t0) + c(t1) > D (t1 - t0) needs only lower bounds).
    """
    base = shapely.Point(0.0, 0.0)
    near, far = [], math.inf
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            distance = math.hypot(*obstacle.center) - obstacle.radius
        else:
            # a lower bound from the coordinates first (no shapely polygon built: a far
            # 4096-point polygon cost 25 ms); the exact distance only where it could be near
            distance = base_distance_bound(obstacle)
            if distance <= reach + beyond:
                distance = float(shapely.distance(base, obstacle.geometry()))
        if distance > reach + beyond:
            far = min(far, distance - reach - 1e-9)
        else:
            near.append(obstacle)
    return tuple(near), far


@functools.lru_cache(maxsize=16)
def _compiled(obstacles: tuple, reach: float, beyond: float) -> tuple[ObstacleGeometry, float]:
    """The near obstacles compiled, and the far ones' distance bound (``far_obstacle_bound``).
    Compiled geometry is read-only, so the checkers of one obstacle set share it: a plan, its
    verification and the node's re-checks build several, and compiling the polygons cost more
    than a 5R plan's whole search (3.6 ms each for family_05r's 12)."""
    near, far = far_obstacle_bound(obstacles, reach, beyond)
    return ObstacleGeometry(near, 0.0), far


class ArmChecker:
    """Exact clearance of whole arm configurations against one scene's obstacles.

    ``safety_margin`` is subtracted from every clearance, so certified motions keep at least that
    distance (the planner's searches use it; pure validity checks use 0).
    """

    def __init__(self, scene: Scene, safety_margin: float = 0.0, exact_within: float = math.inf):
        self.scene = scene
        self.lengths = np.asarray(scene.arm.link_lengths, dtype=float)
        self.radius = scene.arm.link_radius + safety_margin
        # obstacles out of every configuration's reach (a scene's far clutter) cost nothing
        self.obstacles, self.far_clearance = _compiled(tuple(scene.obstacles), float(self.lengths.sum()),
                                                       self.radius + FAR_MARGIN)
        # clearances farther than this from an obstacle may be lower bounds (cheaper, still sound)
        self.exact_within = exact_within
        self.link_checks = 0
        # obstacles (circles, polygons and polygon edges) measured against links: the work
        # clock's count (core/work_clock); here every link meets every obstacle of the set
        self.obstacle_tests = 0
        self._tests_per_link = (len(self.obstacles.edges) + len(self.obstacles.circle_centers)
                                + len(self.obstacles.polygons))
        # a float distance is off by a few roundoffs of the coordinates' magnitude (1e-12 m beside
        # an edge whose ends lie 1e4 m out): taken off the certain clearances with the positions'
        self.distance_rounding = DISTANCE_ROUNDING * (float(self.lengths.sum())
                                                       + self.obstacles.coordinate_scale())

    def float_clearances(self, q: np.ndarray) -> np.ndarray:
        """(M, n): distance from each link (thickened by the radius) to the obstacles, measured at
        the links' float positions (<= 0: they meet, touching included)."""
        q = np.asarray(q, dtype=float).reshape(-1, len(self.lengths))
        points = joint_positions(self.lengths, q)
        a = points[:, :-1].reshape(-1, 2)
        b = points[:, 1:].reshape(-1, 2)
        self.link_checks += len(a)
        self.obstacle_tests += len(a) * self._tests_per_link
        if self.obstacles.empty:
            return np.full(q.shape, self.far_clearance - self.radius)
        # exact_within is on the clearance, the link radius taken off: a bound is used only where
        # it stays above exact_within after that, so it never turns a free link into a collision
        # (a 6 m thick link's free start was called colliding: test_soundness_offsets)
        clearance = self.obstacles.segment_clearance(a, b, self.exact_within + self.radius)
        return np.minimum(clearance, self.far_clearance).reshape(q.shape) - self.radius

    def link_clearances(self, q: np.ndarray) -> np.ndarray:
        """(M, n): ``float_clearances`` less the positions' ``rounding_bound``: positive means
        certainly free (the safe side: the float positions may lie that far from the true ones)."""
        q = np.asarray(q, dtype=float).reshape(-1, len(self.lengths))
        return self.certain_clearances(self.float_clearances(q), q)

    def link_contacts(self, q: np.ndarray) -> np.ndarray:
        """(M, n) bool: the link certainly meets an obstacle wherever rounding put its float
        position: a point of it deeper inside than the positions' and the distance's rounding
        (``segment_contact``), or the base, which is exact, in an obstacle (exact predicates).
        A link that only touches at its float position proves nothing (an obstacle's vertex on
        joint 1's float position can lie 5e-18 m off the true arm)."""
        q = np.asarray(q, dtype=float).reshape(-1, len(self.lengths))
        points = joint_positions(self.lengths, q)
        slack = np.repeat(rounding_bound(self.lengths, q), len(self.lengths)) + self.distance_rounding
        contact = self.obstacles.segment_contact(points[:, :-1].reshape(-1, 2), points[:, 1:].reshape(-1, 2),
                                                 self.radius, slack).reshape(q.shape)
        contact[:, 0] |= self.base_in_contact
        return contact

    @functools.cached_property
    def base_in_contact(self) -> bool:
        """The base is at the origin exactly: a link 1 through an obstacle there meets it (only
        the start's certificate asks, so checkers made for motions never compute it)."""
        origin = np.zeros((1, 2))
        return bool(self.obstacles.segment_contact(origin, origin, self.radius, np.array([self.distance_rounding]))[0]
                    or (self.radius == 0 and self.obstacles.polygons_hold(origin)[0]))

    def certain_clearances(self, float_clearances: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``float_clearances`` of q less what rounding may hide (``link_clearances``)."""
        return float_clearances - (rounding_bound(self.lengths, q)[..., None] + self.distance_rounding)

    def certify_motions(self, qa: np.ndarray, qb: np.ndarray, clear_a: np.ndarray | None = None,
                        clear_b: np.ndarray | None = None, stop: TerminationCondition = never) -> np.ndarray:
        """(M,) bool: the straight motion qa[i] -> qb[i] is collision-free for all t in [0, 1].
        ``stop``: asked before each bisection round (core/termination): Terminated, no verdict."""
        qa = np.asarray(qa, dtype=float).reshape(-1, len(self.lengths))
        qb = np.asarray(qb, dtype=float).reshape(-1, len(self.lengths))
        count = len(qa)
        clear_a = self.link_clearances(qa) if clear_a is None else clear_a
        clear_b = self.link_clearances(qb) if clear_b is None else clear_b
        ok = (clear_a > 0).all(axis=1) & (clear_b > 0).all(axis=1)
        bounds = link_displacement_bounds(self.lengths, qb - qa)
        motion = np.nonzero(ok)[0]
        t0, t1 = np.zeros(len(motion)), np.ones(len(motion))
        c0, c1 = clear_a[motion], clear_b[motion]
        while len(motion):
            if stop():
                raise Terminated(f"stopped certifying {count} motions, {len(motion)} intervals open")
            covered = (c0 + c1 > bounds[motion] * (t1 - t0)[:, None]).all(axis=1)
            pending = ~covered
            motion, t0, t1, c0, c1 = motion[pending], t0[pending], t1[pending], c0[pending], c1[pending]
            if not len(motion):
                break
            floor = np.minimum(MIN_INTERVAL, NEAR_END_SHARE * np.minimum(t0, 1.0 - t1))
            sweep = bounds[motion].max(axis=1) * (t1 - t0)
            too_short = ((t1 - t0) < floor) | (sweep < MIN_SWEEP)
            ok[motion[too_short]] = False
            mid = 0.5 * (t0 + t1)
            q_mid = qa[motion] + mid[:, None] * (qb[motion] - qa[motion])
            c_mid = self.link_clearances(q_mid)
            ok[motion[(c_mid <= 0).any(axis=1)]] = False
            live = ok[motion]
            motion, t0, t1, c0, c1, mid, c_mid = (motion[live], t0[live], t1[live], c0[live],
                                                  c1[live], mid[live], c_mid[live])
            # both halves go on; a motion already failed is dropped
            motion = np.concatenate([motion, motion])
            t0, t1 = np.concatenate([t0, mid]), np.concatenate([mid, t1])
            c0, c1 = np.concatenate([c0, c_mid]), np.concatenate([c_mid, c1])
        return ok[:count]


@dataclass
class Verification:
    """The reference check of a trajectory: ``ok`` when every point and every straight motion
    between points keeps a positive clearance; else the first failing motion."""

    ok: bool
    min_clearance: float    # exact when below VERIFY_EXACT_WITHIN, a lower bound otherwise
    failed_segment: int | None
    link_checks: int
    detail: str = ""


def verify_trajectory(scene: Scene, positions: np.ndarray, stop: TerminationCondition = never) -> Verification:
    """Check every point and every straight motion between consecutive points. ``stop``: the
    termination condition, asked between the bisection's rounds; a verification it cuts short
    raises Terminated (it verified nothing)."""
    positions = np.asarray(positions, dtype=float)
    if positions.ndim != 2 or positions.shape[1] != scene.arm.n or not len(positions):
        return Verification(False, 0.0, None, 0, f"positions must be T x {scene.arm.n}")
    if not np.isfinite(positions).all():
        return Verification(False, 0.0, None, 0, "positions contain non-finite values")
    checker = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
    clearances = checker.link_clearances(positions)
    min_clearance = float(clearances.min())
    if len(positions) == 1:
        ok = min_clearance > 0
        return Verification(ok, min_clearance, None if ok else 0, checker.link_checks,
                            "" if ok else "the only point collides")
    ok = checker.certify_motions(positions[:-1], positions[1:], clearances[:-1], clearances[1:], stop)
    if ok.all():
        return Verification(True, min_clearance, None, checker.link_checks)
    failed = int(np.argmin(ok))
    return Verification(False, min_clearance, failed, checker.link_checks,
                        f"motion from point {failed} to {failed + 1} is not collision-free")
