"""The S-curve: the quickest change of a speed with zero acceleration at both ends, under an
acceleration and a jerk limit, whose phases of constant jerk last ``MIN_PHASE`` at least.

Its acceleration is a triangle (two ramps) or a trapezoid (ramp, hold, ramp) in time. It serves
twice: a straight stretch changes its path speed along S-curves (``time_parameterization``), and
a corner blend changes every joint's velocity along one S-curve shape (``blending``).

Why a minimum phase: published points lie at the phase boundaries, and a controller's cubic or
quintic interpolation derives velocity, acceleration and jerk from their positions, whose float
rounding (about 1e-15 rad) an interval of length h turns into a jerk error of about 12e-15 / h^3:
under 3e-5 rad/s^3 for h >= 1 ms, 20 rad/s^3 for h = 10 us. Time-optimal profiles (ruckig's
among them) have arbitrarily short phases where one profile type turns into another; a shape
that would need a phase shorter than 1 ms takes a longer, gentler one instead (at most about
1 ms more per S-curve).
"""
from __future__ import annotations

import numpy as np

# s: the shortest phase of constant jerk, and so the shortest interval between published points
MIN_PHASE = 1e-3


def s_curve_shape(delta, accel, jerk) -> tuple[np.ndarray, np.ndarray]:
    """(ramp, hold) of the quickest S-curve changing a speed by ``delta`` >= 0 under ``accel``
    and ``jerk`` (jerk <= accel / MIN_PHASE) with no phase shorter than MIN_PHASE: a triangle
    (ramps r >= max(MIN_PHASE, sqrt(delta / J), delta / A)) or a trapezoid (hold >= MIN_PHASE),
    whichever is quicker; (0, 0) for delta 0. Peak acceleration delta / (ramp + hold), jerk
    delta / (ramp (ramp + hold)). The duration 2 ramp + hold is continuous and increasing in
    delta > 0 (the lower envelope of three increasing families that meet where they switch)."""
    delta = np.asarray(delta, dtype=float)
    triangle = np.maximum(np.maximum(np.sqrt(delta / jerk), delta / accel), MIN_PHASE)
    optimal_hold = delta / accel - accel / jerk
    # a trapezoid whose hold would be shorter than MIN_PHASE keeps MIN_PHASE and longer ramps
    held = np.maximum(np.maximum(delta / accel - MIN_PHASE, 0.5 * (np.sqrt(MIN_PHASE ** 2 + 4 * delta / jerk)
                                                                    - MIN_PHASE)), MIN_PHASE)
    long_hold = optimal_hold >= MIN_PHASE
    trapezoid_ramp = np.where(long_hold, accel / jerk, held)
    trapezoid_hold = np.where(long_hold, optimal_hold, MIN_PHASE)
    use_triangle = 2 * triangle <= 2 * trapezoid_ramp + trapezoid_hold
    moving = delta > 0
    ramp = np.where(moving, np.where(use_triangle, triangle, trapezoid_ramp), 0.0)
    return ramp, np.where(moving & ~use_triangle, trapezoid_hold, 0.0)


def speed_change_distance(v_from, v_to, accel, jerk) -> np.ndarray:
    """Arc covered by the S-curve from ``v_from`` to ``v_to`` (its shape is point-symmetric, so
    its mean speed is the mean of the two)."""
    v_from, v_to = np.asarray(v_from, dtype=float), np.asarray(v_to, dtype=float)
    ramp, hold = s_curve_shape(np.abs(v_to - v_from), accel, jerk)
    return 0.5 * (v_from + v_to) * (2 * ramp + hold)
