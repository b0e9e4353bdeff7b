"""Verification of the motion a controller executes between published points: the cubic and
the quintic Hermite interpolation of the published values (``interpolation``), under
continuous motion.

The test is ``verify``'s conservative advancement, with the curve's distance from its chord
added. Over a piece [u0, u1] of one interval, the cubic's Bezier control points bound how far
joint i strays from the straight chord between the piece's ends (E_i: the control points' largest
distance from the chord's matching points, by the convex hull), and the quintic's differences
from the cubic (elevated to degree 5) bound how far the quintic strays from the cubic (D_i). So
every configuration of either curve on the piece is within |dq_i| s + W_i of the piece's first
end and |dq_i| (1 - s) + W_i of its last, W = E + D, and a point of link k moves at most
sum_i (|dq_i| + 2 W_i) R_ik across the piece (the displacement bound holds between any two
configurations). The piece is certified when, for every link, c_k(u0) + c_k(u1) exceeds that;
otherwise it is halved (de Casteljau), all pieces of all intervals in one batch per round. W
shrinks as the square of the piece's length, so the test tends to ``verify``'s for a straight
motion; the same floors end a piece that will not certify (the motion then counts as
unverified).

Rounding: the control points and their halves are float values of the exact curve's, and the
configurations measured are float values too; W gets 2^-44 of the joint's magnitude (about 120
units of roundoff, more than a dozen halvings' and the Hermite sums' rounding), the safe side.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fibration_ros.core.interpolation import elevate, halves, hermite_controls
from fibration_ros.core.kinematics import chain_reach
from fibration_ros.core.scene import Scene
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.core.verify import (MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, VERIFY_EXACT_WITHIN,
                                       ArmChecker, Verification)

_ROUNDING = 2.0 ** -44


@dataclass
class InterpolatedVerification:
    """Per interval between published points: is the controller's interpolation (cubic, and
    quintic when accelerations are published) collision-free throughout; ``min_clearance`` the
    published points' least clearance (a lower bound beyond VERIFY_EXACT_WITHIN)."""

    ok: np.ndarray
    min_clearance: float
    link_checks: int

    @property
    def all_ok(self) -> bool:
        return bool(self.ok.all())


def verify_interpolated(scene: Scene, times, positions, velocities, accelerations=None, intervals=None,
                        clearances=None, should_stop: TerminationCondition = never) -> InterpolatedVerification:
    """Check the interpolation between consecutive published points (``intervals``: which ones;
    None: all; ``clearances``: the points' link clearances, when known). ``should_stop`` is
    asked between rounds; when it says stop, ``Terminated``."""
    positions = np.asarray(positions, dtype=float)
    checker = ArmChecker(scene, exact_within=VERIFY_EXACT_WITHIN)
    if clearances is None:
        clearances = checker.link_clearances(positions)
    count = len(positions) - 1
    ok = np.zeros(max(count, 0), dtype=bool)
    if count < 1:
        return InterpolatedVerification(ok, float(clearances.min()), checker.link_checks)
    h, cubic, quintic = hermite_controls(times, positions, velocities, accelerations)
    rows = np.arange(count) if intervals is None else np.asarray(intervals, dtype=int)
    rows = rows[(clearances[rows] > 0).all(axis=1) & (clearances[rows + 1] > 0).all(axis=1)]
    ok[rows] = True
    difference = (quintic - elevate(elevate(cubic)) if quintic is not None
                  else np.zeros((count, 6, positions.shape[1])))
    pieces = _Pieces(rows, np.zeros(len(rows)), np.ones(len(rows)), cubic[rows], difference[rows],
                     clearances[rows], clearances[rows + 1])
    reach = chain_reach(scene.arm.link_lengths)
    while len(pieces.rows):
        if should_stop():
            raise Terminated(f"the interpolated motion's verification stopped with {len(pieces.rows)} "
                             "pieces open")
        pieces = pieces.uncovered(reach)
        failed = pieces.too_short(reach)
        ok[pieces.rows[failed]] = False
        pieces = pieces.halved(checker, ok, failed)
    return InterpolatedVerification(ok, float(clearances.min()), checker.link_checks)


def with_interpolation(scene: Scene, verdict: Verification, times, positions, velocities, accelerations=None,
                       first: int = 0) -> Verification:
    """``verdict`` (on the points' straight motions) joined with the interpolation's verdict on
    the intervals from ``first`` on: what a controller executes from there is checked too."""
    if not verdict.ok or len(positions) < 2 or first >= len(positions) - 1:
        return verdict
    curved = verify_interpolated(scene, times, positions, velocities, accelerations,
                                 intervals=np.arange(first, len(positions) - 1))
    checks = verdict.link_checks + curved.link_checks
    if curved.ok[first:].all():
        return Verification(True, verdict.min_clearance, None, checks, verdict.detail)
    failed = first + int(np.argmin(curved.ok[first:]))
    return Verification(False, verdict.min_clearance, failed, checks,
                        f"the interpolated motion from point {failed} to {failed + 1} is not collision-free")


@dataclass
class _Pieces:
    """The open pieces [u0, u1] of intervals ``rows``: the cubic's and the quintic-minus-cubic's
    control points there, and the links' clearances at the piece's ends."""

    rows: np.ndarray
    u0: np.ndarray
    u1: np.ndarray
    cubic: np.ndarray
    difference: np.ndarray
    c0: np.ndarray
    c1: np.ndarray

    def take(self, keep) -> "_Pieces":
        return _Pieces(*(values[keep] for values in (self.rows, self.u0, self.u1, self.cubic, self.difference,
                                                     self.c0, self.c1)))

    def sweep(self, reach: np.ndarray) -> np.ndarray:
        """(pieces, links): how far a point of each link may move across the piece."""
        chord = self.cubic[:, -1] - self.cubic[:, 0]
        share = (np.arange(4) / 3)[None, :, None]
        stray = np.abs(self.cubic - (self.cubic[:, :1] + share * chord[:, None])).max(axis=1)
        magnitude = np.abs(self.cubic).max(axis=1) + np.abs(self.difference).max(axis=1)
        widest = stray + np.abs(self.difference).max(axis=1) + _ROUNDING * (1.0 + magnitude)
        return (np.abs(chord) + 2 * widest) @ reach

    def uncovered(self, reach: np.ndarray) -> "_Pieces":
        return self.take(~(self.c0 + self.c1 > self.sweep(reach)).all(axis=1))

    def too_short(self, reach: np.ndarray) -> np.ndarray:
        """Pieces the floors of ``verify`` end: shorter than the interval floor (finer near an
        interval's ends), or moving no link MIN_SWEEP."""
        floor = np.minimum(MIN_INTERVAL, NEAR_END_SHARE * np.minimum(self.u0, 1.0 - self.u1))
        return ((self.u1 - self.u0) < floor) | (self.sweep(reach).max(axis=1) < MIN_SWEEP)

    def halved(self, checker: ArmChecker, ok: np.ndarray, failed: np.ndarray) -> "_Pieces":
        """Both halves of every piece still open; an interval whose middle configuration
        collides fails."""
        live = self.take(~failed & ok[self.rows])
        if not len(live.rows):
            return live
        left, right = halves(live.cubic)
        left_difference, right_difference = halves(live.difference)
        middle = left[:, -1]
        c_middle = checker.link_clearances(middle)
        ok[live.rows[(c_middle <= 0).any(axis=1)]] = False
        u_middle = 0.5 * (live.u0 + live.u1)
        both = _Pieces(np.concatenate([live.rows, live.rows]), np.concatenate([live.u0, u_middle]),
                       np.concatenate([u_middle, live.u1]), np.concatenate([left, right]),
                       np.concatenate([left_difference, right_difference]),
                       np.concatenate([live.c0, c_middle]), np.concatenate([c_middle, live.c1]))
        return both.take(ok[both.rows])
