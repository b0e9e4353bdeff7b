"""What a joint_trajectory_controller executes between two published points, and bounds on it.

Its spline interpolation joins consecutive points (times t0 < t1, h = t1 - t0) per joint with
the cubic Hermite polynomial of their positions and velocities, or, when accelerations are
given too, the quintic Hermite polynomial of all three. In the local parameter u = (t - t0) / h
both are Bezier curves, with control points
    cubic:   p0, p0 + h v0 / 3, p1 - h v1 / 3, p1
    quintic: p0, p0 + h v0 / 5, p0 + 2 h v0 / 5 + h^2 a0 / 20,
             p1 - 2 h v1 / 5 + h^2 a1 / 20, p1 - h v1 / 5, p1.
A Bezier curve lies in the convex hull of its control points, and halving it (de Casteljau)
gives the control points of each half, which converge to the curve: so "every value lies within
these bounds" is proved by subdividing until the hulls do, or refused at a depth. A derivative
is a Bezier curve too (control points m (b_{i+1} - b_i) / h for degree m), which bounds the
velocity, acceleration and jerk between the points.

The published values are what is checked: the times as whole nanoseconds, the positions,
velocities and accelerations as the message carries them.
"""
from __future__ import annotations

import numpy as np

# rad: a position between points may pass a joint limit by this much (the rounding of the
# interpolation itself; points themselves stay within the limits exactly)
BETWEEN_POINTS_ROUNDING = 1e-12
# halvings before a bound that the hull does not prove counts as broken (2^-12 of an interval)
MAX_DEPTH = 12


def hermite_controls(times, positions, velocities, accelerations=None):
    """(h (M,), cubic (M, 4, n), quintic (M, 6, n) or None) for the M intervals."""
    t = np.asarray(times, dtype=float)
    p, v = np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float)
    h = np.diff(t)[:, None]
    p0, p1, v0, v1 = p[:-1], p[1:], v[:-1], v[1:]
    cubic = np.stack([p0, p0 + h * v0 / 3, p1 - h * v1 / 3, p1], axis=1)
    if accelerations is None:
        return h[:, 0], cubic, None
    a = np.asarray(accelerations, dtype=float)
    a0, a1 = a[:-1], a[1:]
    quintic = np.stack([p0, p0 + h * v0 / 5, p0 + 2 * h * v0 / 5 + h * h * a0 / 20,
                        p1 - 2 * h * v1 / 5 + h * h * a1 / 20, p1 - h * v1 / 5, p1], axis=1)
    return h[:, 0], cubic, quintic


def chord_stray(times, positions, velocities, accelerations=None) -> np.ndarray:
    """(M, n): how far, at most, the cubic or quintic interpolation between two points strays
    from their straight chord in each joint (the control points' largest distance from the
    chord's matching points, by the convex hull); zero where it stays on the chord up to float
    rounding (there the chord is the path the interpolation traverses)."""
    _, cubic, quintic = hermite_controls(times, positions, velocities, accelerations)
    stray = np.zeros(cubic.shape[::2])
    for curve in (cubic,) if quintic is None else (cubic, quintic):
        share = (np.arange(curve.shape[1]) / (curve.shape[1] - 1))[None, :, None]
        gap = np.abs(curve - (curve[:, :1] + share * (curve[:, -1:] - curve[:, :1])))
        rounding = 1e-12 * (1.0 + np.abs(curve))
        stray = np.maximum(stray, np.where(gap > rounding, gap, 0.0).max(axis=1))
    return stray


def elevate(controls: np.ndarray) -> np.ndarray:
    """The same curve as a Bezier curve one degree higher ((M, m + 1, n) -> (M, m + 2, n))."""
    m = controls.shape[1] - 1
    share = (np.arange(1, m + 1) / (m + 1))[None, :, None]
    inner = share * controls[:, :-1] + (1 - share) * controls[:, 1:]
    return np.concatenate([controls[:, :1], inner, controls[:, -1:]], axis=1)


def halves(controls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau at u = 1/2: the control points of the first and of the second half."""
    left, right = [controls[:, 0]], [controls[:, -1]]
    level = controls
    while level.shape[1] > 1:
        level = 0.5 * (level[:, :-1] + level[:, 1:])
        left.append(level[:, 0])
        right.append(level[:, -1])
    return np.stack(left, axis=1), np.stack(right[::-1], axis=1)


def derivative(controls: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Control points of the time derivative of curves over intervals of length ``h``."""
    m = controls.shape[1] - 1
    return m * np.diff(controls, axis=1) / h[:, None, None]


def within(controls: np.ndarray, low, high, depth: int = MAX_DEPTH) -> np.ndarray:
    """(M,) bool: every value of every curve lies in [low, high] (per joint, broadcast), proved
    on the hulls of up to 2^depth pieces; False where a piece's hull still leaves the bounds."""
    low, high = np.broadcast_to(low, controls.shape[2:]), np.broadcast_to(high, controls.shape[2:])
    ok = np.ones(len(controls), dtype=bool)
    rows, pieces = np.arange(len(controls)), controls
    for level in range(depth + 1):
        inside = ((pieces.min(axis=1) >= low) & (pieces.max(axis=1) <= high)).all(axis=1)
        # a piece whose end values already leave the bounds is a real crossing: no need to split
        ends = pieces[:, [0, -1]]
        ends_out = ~((ends >= low[None, None]) & (ends <= high[None, None])).all(axis=(1, 2))
        ok[rows[ends_out]] = False
        open_ = ~inside & ~ends_out & ok[rows]
        if level == depth:
            ok[rows[open_]] = False
        rows, pieces = rows[open_], pieces[open_]
        if not len(rows):
            break
        left, right = halves(pieces)
        rows, pieces = np.concatenate([rows, rows]), np.concatenate([left, right])
    return ok


def limit_violations(times, positions, velocities, accelerations, lower, upper, max_velocity,
                     max_acceleration, max_jerk=None) -> np.ndarray:
    """(M,) bool: between these two points, the cubic or the quintic interpolation leaves the
    joint limits (beyond BETWEEN_POINTS_ROUNDING) or passes a velocity, acceleration or (when
    given) jerk limit."""
    h, cubic, quintic = hermite_controls(times, positions, velocities, accelerations)
    broken = np.zeros(len(h), dtype=bool)
    for curve in (cubic,) if quintic is None else (cubic, quintic):
        broken |= ~within(curve, np.asarray(lower) - BETWEEN_POINTS_ROUNDING,
                          np.asarray(upper) + BETWEEN_POINTS_ROUNDING)
        bounds = [max_velocity, max_acceleration] + ([] if max_jerk is None else [max_jerk])
        rate = curve
        for bound in bounds:
            rate = derivative(rate, h)
            bound = np.asarray(bound, dtype=float)
            broken |= ~within(rate, -bound, bound)
    return broken
