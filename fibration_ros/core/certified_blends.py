"""Which corners are blended: each blend certified as the controller will execute it, or the
arm stops at that corner.

1. Each corner gets a first speed from its blend itself (``initial_caps``): the fastest
   candidate whose sampled blend keeps a share of the path's clearance there. A guess, which
   steps 2-4 certify or correct.
2. The motion is timed (``time_parameterization``) and its points published.
3. Every interval between published points is checked three ways: the controller's cubic and
   quintic interpolation of them, under continuous motion (``verify_interpolated``); the straight
   motion between them (``verify``: for a controller that interpolates positions only, and for
   the node's re-checks, which take the points as a polyline); and the joint, velocity,
   acceleration and jerk limits between them (``interpolation.limit_violations``).
4. An interval whose straight chord alone fails is split (the same motion, with more points, so
   its chords come closer to it); an interval that still fails names the corners whose speeds
   shaped it: their caps are lowered by SLOWDOWN (a blend's deviation shrinks as the square of
   its speed) and 2-3 repeat; a corner slowed ``MAX_SLOWDOWNS`` times gets cap 0: the arm stops
   there, and the motion next to it follows the verified straight pieces exactly.

An interval is certified by its own published values alone, so one already certified is not
checked again in a later round.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fibration_ros.core import blending
from fibration_ros.core.blending import Polyline, Turns
from fibration_ros.core.interpolation import chord_stray, limit_violations
from fibration_ros.core.kinematics import chain_reach
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.core.time_parameterization import (JointLimits, Motion, PublishedPoints, integrate, path_limits,
                                                       published_points, time_parameterize, turns_at)
from fibration_ros.core.verify import VERIFY_EXACT_WITHIN, ArmChecker
from fibration_ros.core.verify_interpolated import verify_interpolated

# a failing corner's speed is divided by this (its blend's deviation halves) ...
SLOWDOWN = 2.0 ** 0.5
# ... at most this many times before the arm stops there instead (deviation 2^-10 of the first)
MAX_SLOWDOWNS = 10
# an interval whose chord alone fails is split into at most this many (the chords come closer)
MAX_SPLITS = 8
# speeds tried per corner for its cap (the slowest 2^-4 of the fastest), and configurations
# sampled along each blend
CANDIDATES = 17
SAMPLES = 5


@dataclass
class BlendReport:
    """What became of the corners: ``blended`` of ``corners`` are passed without stopping."""

    corners: int
    blended: int
    rounds: int
    link_checks: int
    min_clearance: float    # at the published points (exact below VERIFY_EXACT_WITHIN)

    def to_dict(self) -> dict:
        return {"corners": self.corners, "blended": self.blended, "stopped": self.corners - self.blended,
                "rounds": self.rounds}


def initial_caps(polyline: Polyline, limits: JointLimits, checker: ArmChecker, margin: float = 0.0) -> np.ndarray:
    """Step 1: each inner corner's speed cap, from the blends themselves: the fastest of
    CANDIDATES speeds (the pieces' limit, then down by 2^(1/4) each) whose blend, sampled at
    SAMPLES times, keeps every link at least CLEARANCE_SHARE of the clearance the polyline has
    near the corner, or ``margin`` (m) if that is more, but no more than the polyline has;
    corners that turn together at those caps (their blends overlap) are sampled again as their
    group. A guess: the motion is certified itself (steps 2-4)."""
    if not polyline.inner_corners:
        return np.zeros(0)
    velocity, accel, jerk = limits.planned()
    piece_tops, _, _ = path_limits(polyline, velocity, accel, jerk)
    singles = Turns.singles(polyline.inner_corners)
    tops = blending.turn_speed_tops(polyline, singles, piece_tops)
    accel_need, jerk_need = blending.turn_needs(singles.magnitudes(polyline), accel, jerk)
    reach = np.minimum(blending.blend_extent(tops, accel_need, jerk_need), polyline.lengths.max())
    near = blending.clearance_near(polyline, singles, checker.link_clearances, reach)
    caps = _sampled_caps(polyline, singles, tops, accel, jerk, checker, near, margin)
    turns = turns_at(polyline, caps, piece_tops, accel, jerk)
    grouped = turns.last > turns.first
    if grouped.any():
        group_tops = np.minimum.reduceat(caps, turns.first)
        group_caps = _sampled_caps(polyline, turns, group_tops, accel, jerk, checker,
                                   np.minimum.reduceat(near, turns.first), margin, only=grouped)
        caps = np.where(grouped[turns.members()], group_caps[turns.members()], caps)
    return caps


def _sampled_caps(polyline: Polyline, turns: Turns, tops, accel, jerk, checker: ArmChecker, near,
                  margin: float, only=None) -> np.ndarray:
    """(T,) per turn the fastest candidate speed whose blend keeps, at its samples, CLEARANCE_SHARE
    of ``near`` or ``margin``, whichever is more, but no more than ``near`` (0 when none does);
    turns outside ``only`` keep ``tops``. A binary search on the candidates, all turns at once
    (a slower blend strays less)."""
    accel_need, jerk_need = blending.turn_needs(turns.magnitudes(polyline), accel, jerk)
    ladder = 2.0 ** (-0.25 * np.arange(CANDIDATES + 1))
    ladder[-1] = 0.0                                   # past the last candidate: a stop
    kept = np.minimum(near, np.maximum(blending.CLEARANCE_SHARE * near, margin))
    which = np.arange(len(turns)) if only is None else np.nonzero(only)[0]
    low, high = np.zeros(len(which), dtype=int), np.full(len(which), CANDIDATES)
    while (low < high).any():
        open_ = np.nonzero(low < high)[0]
        middle = (low[open_] + high[open_]) // 2
        samples = np.concatenate([_blend_samples(polyline, turns, which[i], tops[which[i]] * ladder[k],
                                                 accel_need[which[i]], jerk_need[which[i]])
                                  for i, k in zip(open_, middle)])
        clearances = checker.link_clearances(samples).reshape(len(open_), SAMPLES, -1)
        keeps = (clearances >= kept[which[open_]][:, None, :]).all(axis=(1, 2))
        high[open_] = np.where(keeps, middle, high[open_])
        low[open_] = np.where(keeps, low[open_], middle + 1)
    caps = np.array(tops, dtype=float)
    caps[which] = tops[which] * ladder[high]
    return caps


def _blend_samples(polyline: Polyline, turns: Turns, g: int, speed, accel_need, jerk_need) -> np.ndarray:
    """(SAMPLES, n) configurations of turn g's blend at ``speed``, spread over its duration."""
    shape = blending.blend_shape(speed, accel_need, jerk_need)
    durations, jerks, position, velocity = blending.turn_slots(polyline, int(turns.first[g]), int(turns.last[g]),
                                                               float(speed), float(shape.ramp), float(shape.hold))
    slots = Motion(durations, *(x[0] for x in integrate(durations[None], jerks[None], position[None], velocity[None],
                                                        np.zeros((1, len(position))))), jerks,
                   np.zeros((len(durations), 2), dtype=int), position, np.zeros(0))
    return slots.state_at(np.linspace(0.0, slots.duration, SAMPLES + 2)[1:-1])[0]


def _corners_of(tags: np.ndarray, caps: np.ndarray) -> np.ndarray:
    """The corners named by segment tags (first, last; -1: none) that still have a speed."""
    named = [np.arange(max(lo, hi if lo < 0 else lo), (lo if hi < 0 else hi) + 1) for lo, hi in tags
             if max(lo, hi) >= 0]
    corners = np.unique(np.concatenate(named)) if named else np.zeros(0, dtype=int)
    return corners[caps[corners] > 0]


def certified_motion(scene: Scene, positions, limits: JointLimits, margin: float = 0.0, caps=None,
                     should_stop: TerminationCondition = never) -> tuple[PublishedPoints | None, BlendReport]:
    """The published points of the motion along the verified path ``positions`` (module
    docstring), or None when even the motion that stops at every failing corner fails (the
    verifier's floors, never seen on a verified path); ``margin`` as in ``initial_caps``;
    ``caps``: the corners' first speeds, instead of step 1's; ``should_stop`` as in
    verify_interpolated."""
    polyline = Polyline.of(positions)
    checker = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
    caps = initial_caps(polyline, limits, checker, margin) if caps is None else np.array(caps, dtype=float)
    slowed = np.zeros(len(caps), dtype=int)
    check = _Checks(scene, limits, checker, should_stop)
    while True:
        motion = time_parameterize(polyline, limits, caps)
        points, failed = _published(motion, scene.arm, check)
        report = BlendReport(polyline.inner_corners, int((motion.corner_speeds > 0).sum()), check.rounds,
                             check.link_checks + checker.link_checks, check.clearance)
        if not len(failed):
            return points, report
        corners = _corners_of(np.unique(motion.corners[points.segments[failed]], axis=0), caps)
        if not len(corners):
            return None, report
        slowed[corners] += 1
        caps[corners] = np.where(slowed[corners] >= MAX_SLOWDOWNS, 0.0, caps[corners] / SLOWDOWN)


def _published(motion, arm, check: "_Checks") -> tuple[PublishedPoints, np.ndarray]:
    """The motion's points, and the intervals that fail. An interval whose chord strays far
    from it, against the clearance at its ends, is split at once into as many equal intervals
    as bring the chords within half that clearance (the motion is the same, its chords closer
    to it: a chord's stray shrinks as the square of its length); one whose chord alone still
    fails is halved, up to MAX_SPLITS pieces."""
    splits = np.ones(len(motion.durations), dtype=int)
    points = published_points(motion, arm.lower, arm.upper, splits)
    stray = chord_stray(points.times, points.positions, points.velocities, points.accelerations)
    if stray.any():
        clear = np.maximum(check.checker.link_clearances(points.positions), 1e-300)
        need = (stray @ chain_reach(arm.link_lengths)) / (0.5 * np.minimum(clear[:-1], clear[1:]))
        pieces = np.minimum(MAX_SPLITS, np.ceil(np.sqrt(need.max(axis=1)))).astype(int)
        np.maximum.at(splits, points.segments, pieces)
        points = published_points(motion, arm.lower, arm.upper, splits)
    while True:
        failed, chord_only = check(points)
        segments = np.unique(points.segments[chord_only])
        if len(failed) or not len(segments) or (splits[segments] >= MAX_SPLITS).any():
            return points, np.union1d(failed, chord_only)
        splits[segments] = np.minimum(MAX_SPLITS, 2 * splits[segments])
        points = published_points(motion, arm.lower, arm.upper, splits)


class _Checks:
    """Step 3 on the intervals not certified before (an interval is certified by its own
    published values alone)."""

    def __init__(self, scene: Scene, limits: JointLimits, checker: ArmChecker, should_stop):
        self.scene, self.limits, self.checker, self.should_stop = scene, limits, checker, should_stop
        self.certified: set[bytes] = set()
        self.rounds, self.link_checks, self.clearance = 0, 0, np.inf

    def __call__(self, points: PublishedPoints) -> tuple[np.ndarray, np.ndarray]:
        """(intervals failing the interpolation or the limits, intervals failing their chord only)."""
        self.rounds += 1
        t, q, v, a = points.times, points.positions, points.velocities, points.accelerations
        clear = self.checker.link_clearances(q)
        self.clearance = min(self.clearance, float(clear.min()))
        nothing = np.zeros(0, dtype=int)
        if len(t) < 2:
            return (nothing if clear.min() > 0 else np.zeros(1, dtype=int)), nothing
        values = np.concatenate([np.diff(t)[:, None], q[:-1], v[:-1], a[:-1], q[1:], v[1:], a[1:]], axis=1)
        keys = [row.tobytes() for row in values]
        new = np.array([i for i, key in enumerate(keys) if key not in self.certified], dtype=int)
        if not len(new):
            return nothing, nothing
        arm, limits = self.scene.arm, self.limits
        broken = limit_violations(t, q, v, a, arm.lower, arm.upper, limits.velocity, limits.acceleration,
                                  limits.jerk)[new]
        curved = verify_interpolated(self.scene, t, q, v, a, intervals=new, clearances=clear,
                                     should_stop=self.should_stop)
        self.link_checks += curved.link_checks
        # a straight interval's chord is what its interpolation traverses: certified with it
        bent = new[chord_stray(t, q, v, a)[new].any(axis=1)]
        chord = np.ones(len(t) - 1, dtype=bool)
        chord[bent] = self.checker.certify_motions(q[bent], q[bent + 1], clear[bent], clear[bent + 1])
        good = ~broken & curved.ok[new] & chord[new]
        self.certified.update(keys[i] for i in new[good])
        failed = new[~(~broken & curved.ok[new])]
        return failed, new[~chord[new] & ~np.isin(new, failed)]
