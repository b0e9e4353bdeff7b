"""Time-optimal timing of the verified piecewise-linear joint path under per-joint velocity and
acceleration limits (what MoveIt's default, TOTG, does, without its blends).

Why our own and not a library: the geometric path must stay the verified one. TOTG (Kunz and
Stilman) rounds every corner with a circular blend, ruckig plans each joint between waypoints
(its phase synchronization gives straight lines only rest-to-rest), and toppra's README announces
the end of its Python support. On a path made of straight pieces the time-optimal answer is
closed-form, so it is computed exactly:

- A corner (consecutive segments not collinear) is passed at rest: the velocity q' = s' u jumps
  in direction at a corner unless s' = 0, and a jump needs unbounded acceleration. So every
  trajectory that follows the path with bounded accelerations stops there, and TOTG's velocity
  limit curve drops to zero at such a point too (without a blend).
- A straight piece (a run of collinear segments; the densified path has many) with unit
  direction u is a 1-D problem in the arc length s: joint i moves at u_i s', so
  s' <= V = min v_i / |u_i| and |s''| <= A = min a_i / |u_i|. Rest to rest, the time-optimal
  profile is bang-bang: accelerate at A, cruise at V if the piece is long enough, brake at A.

Sampling: every verified point is kept (at the time the profile passes it) and points are added
every ``sample_period`` or less, each on the verified segment it falls in (linear interpolation
of the verified points by arc length), so the piecewise-linear path through the published points
is exactly the verified one. Positions, velocities and accelerations come from the profile; at
a stop (first point, last point, every corner) velocity and acceleration are reported as zero.
A controller's spline between two points of one straight piece stays on that piece's line, as
every joint's data there are multiples of the same u.
"""
from __future__ import annotations

import math

import numpy as np

from fibration_ros.core.scene import SceneError

# rad/s^2 when the caller gives no acceleration limit (the node's max_joint_acceleration default)
DEFAULT_MAX_JOINT_ACCELERATION = 2.0
# s between published points at most: 50 Hz, finer than joint_trajectory_controller needs
SAMPLE_PERIOD = 0.02
# unit directions closer than this count as one straight piece (velocity jump <= 1e-9 |q'|)
COLLINEAR = 1e-9
# limits are used shrunk by this factor so rounding never lets a sample exceed them
LIMIT_SHRINK = 1.0 - 1e-9


def _limits(value, n: int, what: str, allow_inf: bool) -> np.ndarray:
    limits = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float)
    if limits.shape != (n,):
        raise SceneError(f"{what} must be a number or one value per joint ({n}), got {len(limits)} values")
    if not (np.all(limits > 0) and (allow_inf or np.all(np.isfinite(limits)))):
        raise SceneError(f"{what} must be positive{'' if allow_inf else ' and finite'}, got {limits.tolist()}")
    return limits


def time_parameterize(positions, max_velocity, max_acceleration=None, sample_period: float = SAMPLE_PERIOD):
    """(times, positions, velocities, accelerations) of the time-optimal motion along the
    piecewise-linear path through ``positions`` (T x n), at rest at both ends and every corner.

    ``max_velocity`` / ``max_acceleration``: a scalar or one value per joint (rad/s, rad/s^2; a
    velocity may be inf). ``max_acceleration`` None means DEFAULT_MAX_JOINT_ACCELERATION.
    """
    points = np.asarray(positions, dtype=float)
    if points.ndim != 2 or len(points) == 0 or not np.all(np.isfinite(points)):
        raise SceneError("positions must be a non-empty (T, n) array of finite joint values")
    n = points.shape[1]
    velocity = _limits(max_velocity, n, "max_joint_velocity", allow_inf=True)
    acceleration = _limits(DEFAULT_MAX_JOINT_ACCELERATION if max_acceleration is None else max_acceleration,
                           n, "max_joint_acceleration", allow_inf=False)
    if not (math.isfinite(sample_period) and sample_period > 0):
        raise SceneError(f"sample_period must be positive, got {sample_period}")
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    points = points[np.concatenate([[True], steps > 1e-12])]   # repeated points carry no motion
    if len(points) == 1:
        zero = np.zeros_like(points)
        return np.zeros(1), points, zero, zero.copy()

    segments = np.diff(points, axis=0)
    lengths = np.linalg.norm(segments, axis=1)
    directions = segments / lengths[:, None]
    corner = np.linalg.norm(np.diff(directions, axis=0), axis=1) > COLLINEAR
    # piece p runs over points bounds[p] .. bounds[p + 1]
    bounds = np.concatenate([[0], np.nonzero(corner)[0] + 1, [len(points) - 1]])
    arc = np.concatenate([[0.0], np.cumsum(lengths)])     # arc length of every verified point

    # the start, at rest; each piece then adds its points after its own start
    times, out_positions = [np.zeros(1)], [points[:1]]
    out_velocities, out_accelerations = [np.zeros((1, n))], [np.zeros((1, n))]
    clock = 0.0
    for first, last in zip(bounds[:-1], bounds[1:]):
        u = (points[last] - points[first]) / (arc[last] - arc[first])
        moving = np.abs(u) > 0
        top_speed = LIMIT_SHRINK * np.min(velocity[moving] / np.abs(u[moving]))
        top_accel = LIMIT_SHRINK * np.min(acceleration[moving] / np.abs(u[moving]))
        profile = _Profile(arc[last] - arc[first], top_speed, top_accel)
        # the verified points of the piece (its start is already out) and a uniform grid
        verified = profile.time_at(arc[first + 1:last + 1] - arc[first])
        # a grid time within `gap` of a verified one is dropped, which widens an interval by at
        # most `gap`: the grid is 0.1 % finer than the period so intervals stay within it
        count = max(1, math.ceil(profile.duration / (0.999 * sample_period)))
        grid = np.linspace(0.0, profile.duration, count + 1)[1:-1]
        gap = 1e-3 * profile.duration / count
        right = np.clip(np.searchsorted(verified, grid), 0, len(verified) - 1)
        nearest = np.minimum(np.abs(grid - verified[right]), np.abs(grid - verified[np.maximum(right - 1, 0)]))
        local = np.concatenate([verified, grid[nearest > gap]])
        is_verified = np.concatenate([np.ones(len(verified), bool), np.zeros(int((nearest > gap).sum()), bool)])
        order = np.argsort(local, kind="stable")
        local, is_verified = local[order], is_verified[order]
        s, speed, accel = profile.state(local)
        # a point on the verified segment it falls in (verified points themselves exactly)
        along = arc[first] + s
        piece_positions = np.stack([np.interp(along, arc[first:last + 1], points[first:last + 1, j])
                                    for j in range(n)], axis=1)
        verified_index = first + 1 + np.cumsum(is_verified) - 1
        piece_positions[is_verified] = points[verified_index[is_verified]]
        speed[-1], accel[-1] = 0.0, 0.0    # the piece ends at rest (a corner or the goal)
        times.append(clock + local)
        out_positions.append(piece_positions)
        out_velocities.append(speed[:, None] * u)
        out_accelerations.append(accel[:, None] * u)
        clock += profile.duration
    return (np.concatenate(times), np.concatenate(out_positions), np.concatenate(out_velocities),
            np.concatenate(out_accelerations))


class _Profile:
    """Time-optimal rest-to-rest motion over arc length ``length``: |s'| <= speed, |s''| <= accel."""

    def __init__(self, length: float, speed: float, accel: float):
        self.length, self.accel = length, accel
        # cruise only when the piece is long enough to reach the top speed (speed may be inf)
        self.peak = min(speed, math.sqrt(length * accel))
        self.ramp_time = self.peak / accel
        self.ramp_length = 0.5 * self.peak * self.ramp_time
        self.cruise_time = max(0.0, length - 2 * self.ramp_length) / self.peak
        self.duration = 2 * self.ramp_time + self.cruise_time

    def time_at(self, s: np.ndarray) -> np.ndarray:
        """Inverse of s(t) (s in [0, length])."""
        s = np.clip(s, 0.0, self.length)
        rising = np.sqrt(2 * np.minimum(s, self.ramp_length) / self.accel)
        cruising = np.clip(s - self.ramp_length, 0.0, None) / self.peak
        falling_left = np.sqrt(2 * np.clip(self.length - s, 0.0, None) / self.accel)
        return np.where(s <= self.length - self.ramp_length, rising + np.minimum(cruising, self.cruise_time),
                        self.duration - falling_left)

    def state(self, t: np.ndarray):
        """(s, s', s'') at times t; s'' is that of the phase that starts at t."""
        t = np.clip(t, 0.0, self.duration)
        braking = t - self.ramp_time - self.cruise_time
        s = np.where(t < self.ramp_time, 0.5 * self.accel * t * t,
                     np.where(braking < 0, self.ramp_length + self.peak * (t - self.ramp_time),
                              self.length - 0.5 * self.accel * (self.duration - t) ** 2))
        speed = np.where(t < self.ramp_time, self.accel * t,
                         np.where(braking < 0, self.peak, self.accel * (self.duration - t)))
        accel = np.where(t < self.ramp_time, self.accel, np.where(braking < 0, 0.0, -self.accel))
        return np.clip(s, 0.0, self.length), np.minimum(speed, self.peak), accel
