"""Controller-ready timing: a C2, jerk-limited motion whose published points a controller's cubic
and quintic interpolation both reproduce, within every limit between the points; the motion
that stops at corners stays on the path, and each straight stretch is as quick as ruckig's
time-optimal profile for the same end states (an independent oracle)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fibration_ros.core.blending import Polyline
from fibration_ros.core.densify import densify
from fibration_ros.core.result import Trajectory
from fibration_ros.core.s_curve import MIN_PHASE, speed_change_distance
from fibration_ros.core.scene import SceneError
from fibration_ros.core.time_parameterization import (DEFAULT_MAX_JOINT_ACCELERATION, MAX_POINT_STEP, joint_limits,
                                                       published_points, stretch_slots, time_parameterize)

from oracles.independent_checker import hermite_polynomials, interpolation_extremes


def check_controller_ready(trajectory: Trajectory, velocity, acceleration, jerk=None):
    """What a controller needs, read from the published values only: strictly increasing whole
    nanosecond times, rest at both ends, the cubic and the quintic interpolation the same motion
    (up to rounding), and every limit held at the points and between them."""
    t, q, v, a = (trajectory.time_from_start, trajectory.positions, trajectory.velocities,
                  trajectory.accelerations)
    n = q.shape[1]
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert np.abs(np.round(t * 1e9) - t * 1e9).max() < 1e-3     # whole nanoseconds
    assert not v[0].any() and not v[-1].any() and not a[0].any() and not a[-1].any()
    if len(t) < 2:
        return
    assert np.abs(np.diff(q, axis=0)).max() <= MAX_POINT_STEP * (1 + 1e-9)
    # the two interpolations are one motion: within 1e-9 rad of each other throughout
    cubic, quintic = hermite_polynomials(t, q, v, a)
    tau = np.linspace(0.0, 1.0, 17)[None, None, :] * np.diff(t)[:, None, None]
    gap = (sum(quintic[..., k, None] * tau ** k for k in range(6))
           - sum(cubic[..., k, None] * tau ** k for k in range(4)))
    assert np.abs(gap).max() <= 1e-9
    peaks = interpolation_extremes(t, q, v, a)
    for name, limit in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
        if limit is not None:
            assert np.all(peaks[name] <= np.broadcast_to(limit, (n,))), (name, peaks[name], limit)


def on_path(trajectory: Trajectory, path: np.ndarray) -> float:
    """The largest distance (rad) of the interpolated motion, densely sampled, from the path."""
    t, q, v, a = (trajectory.time_from_start, trajectory.positions, trajectory.velocities,
                  trajectory.accelerations)
    tau = np.linspace(0.0, 1.0, 33)[None, :, None] * np.diff(t)[:, None, None]
    worst = 0.0
    for polynomial in hermite_polynomials(t, q, v, a):
        samples = sum(polynomial[:, None, :, k] * tau[..., 0][..., None] ** k for k in range(polynomial.shape[-1]))
        samples = samples.reshape(-1, q.shape[1])
        a0, b0 = path[:-1], path[1:]
        d = b0 - a0
        share = np.clip(((samples[:, None] - a0) * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-300), 0, 1)
        gap = np.linalg.norm(samples[:, None] - (a0 + share[..., None] * d), axis=-1).min(axis=1)
        worst = max(worst, float(gap.max()))
    return worst


@pytest.mark.parametrize("velocity, acceleration, jerk", [(1.0, 2.0, None), ([0.5, 1.5, 3.0], [1.0, 4.0, 0.3], None),
                                                          ([math.inf, 0.2, 1.0], 2.0, [5.0, 1.0, 50.0])])
def test_the_stop_at_corner_motion_stays_on_the_path_within_every_limit(velocity, acceleration, jerk):
    rng = np.random.default_rng(11)
    corners = np.cumsum(rng.normal(scale=0.6, size=(7, 3)), axis=0)
    path = densify(list(corners), 0.05)
    trajectory = Trajectory.timed(("a", "b", "c"), path, velocity, acceleration, jerk)
    check_controller_ready(trajectory, velocity, acceleration, jerk)
    assert on_path(trajectory, corners) < 1e-9
    # the arm rests at every corner, and at no other point
    resting = np.flatnonzero(~trajectory.velocities.any(axis=1))
    assert len(resting) == len(corners)
    assert np.abs(trajectory.positions[resting] - corners).max() < 1e-12
    assert trajectory.corners == {"corners": 5, "blended": 0, "stopped": 5}


ruckig = pytest.importorskip("ruckig")


def ruckig_duration(length, v0, v1, top, accel, jerk):
    """ruckig's time-optimal profile along one axis from (0, v0, 0) to (length, v1, 0), never
    backwards."""
    generator, task, result = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    task.current_position, task.current_velocity, task.current_acceleration = [0.0], [v0], [0.0]
    task.target_position, task.target_velocity, task.target_acceleration = [length], [v1], [0.0]
    task.max_velocity, task.max_acceleration, task.max_jerk, task.min_velocity = [top], [accel], [jerk], [0.0]
    generator.calculate(task, result)
    return result.duration


@settings(max_examples=60, deadline=None)
@given(length=st.floats(0.01, 5.0), v0=st.floats(0.0, 1.0), v1=st.floats(0.0, 1.0), top=st.floats(0.2, 3.0),
       accel=st.floats(0.1, 10.0), ramp=st.floats(MIN_PHASE, 2.0))
def test_a_stretch_is_as_quick_as_ruckigs_time_optimal_profile(length, v0, v1, top, accel, ramp):
    """Between the same end states, under the same limits, at most 4 MIN_PHASE slower (the
    phases kept 1 ms long, two S-curves) and never quicker (ruckig's is optimal)."""
    v0, v1 = v0 * top, v1 * top
    jerk = accel / ramp
    # room the stretch needs for its change of speed, as the corner speeds guarantee
    length = max(length, float(speed_change_distance(v0, v1, accel, jerk)) * 1.001)
    durations, jerks = stretch_slots(np.array([length]), np.array([v0]), np.array([v1]), np.array([top]),
                                     np.array([accel]), np.array([jerk]))
    ours = durations.sum()
    optimum = ruckig_duration(length, v0, v1, top, accel, jerk)
    assert optimum - 1e-9 <= ours <= optimum + 4 * MIN_PHASE + 1e-9
    # the phases cover the stretch exactly and keep MIN_PHASE (a cruise alone may be shorter)
    used = durations[durations > 0]
    assert np.all((used >= MIN_PHASE * (1 - 1e-9)) | (np.count_nonzero(durations) == 1))


def test_a_straight_path_rest_to_rest_is_the_closed_form_double_s():
    """One line, rest to rest: the double-S profile with 1 ms acceleration ramps (no jerk limit
    given), whatever the densification; every phase boundary a point, no other."""
    direction = np.array([0.6, -0.8])
    velocity, acceleration = np.array([0.9, 0.5]), np.array([3.0, 1.2])
    speed, accel = min(velocity / np.abs(direction)), min(acceleration / np.abs(direction))
    for points in (2, 97):
        path = np.linspace([0.3, 0.1], np.array([0.3, 0.1]) + 1.2 * direction, points)
        trajectory = Trajectory.timed(("a", "b"), path, velocity, acceleration)
        shrink = 1 - 1e-4      # the limits are planned 0.01 % tight
        # L / V + V / A + A / J: the bang-bang time and one ramp of A / J = MIN_PHASE
        double_s = 1.2 / (speed * shrink) + speed / accel + MIN_PHASE
        assert trajectory.time_from_start[-1] == pytest.approx(double_s, abs=1e-6)
        assert len(trajectory.positions) == 8      # ramp, hold, ramp, cruise, ramp, hold, ramp
        check_controller_ready(trajectory, velocity, acceleration)


def test_defaults_degenerate_paths_and_bad_limits():
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    trajectory = Trajectory.timed(("a", "b"), path, 1.0)
    assert DEFAULT_MAX_JOINT_ACCELERATION == 2.0
    assert trajectory.time_from_start[-1] == pytest.approx(1.5 + MIN_PHASE, abs=1e-3)
    assert trajectory.to_dict()["accelerations"][1][0] == pytest.approx(2.0, rel=1e-3)
    still = Trajectory.timed(("a", "b"), np.array([[0.1, 0.2], [0.1, 0.2]]), 1.0)
    assert len(still.positions) == 1 and still.time_from_start.tolist() == [0.0]
    for velocity, acceleration, jerk, message in [
            ([1.0], None, None, "one value per joint"), (0.0, None, None, "positive"),
            (1.0, -1.0, None, "positive"), (math.nan, None, None, "positive"), (1.0, math.inf, None, "finite"),
            (1.0, [1.0, 2.0, 3.0], None, "per joint"), (1.0, None, 0.0, "max_joint_jerk must be positive"),
            (1.0, None, math.inf, "finite"), (1.0, None, [1.0, 2.0, 3.0], "per joint")]:
        with pytest.raises(SceneError, match=message):
            Trajectory.timed(("a", "b"), path, velocity, acceleration, jerk)


def test_blended_corners_keep_every_limit_and_the_deviation_bound():
    """Corners passed at their caps: velocity a convex combination of the pieces' (within their
    limits), C2, and the motion no farther from the polyline than the blends' bound."""
    from fibration_ros.core import blending
    rng = np.random.default_rng(5)
    corners = np.cumsum(rng.normal(scale=0.8, size=(6, 4)), axis=0)
    polyline = Polyline.of(corners)
    limits = joint_limits(4, [1.0, 0.7, 1.3, 2.0], [2.0, 1.0, 3.0, 2.0], [8.0, 20.0, 5.0, 40.0])
    motion = time_parameterize(polyline, limits, np.full(polyline.inner_corners, 10.0))
    assert (motion.corner_speeds > 0).all()
    trajectory = Trajectory.of_points("abcd", published_points(motion))
    check_controller_ready(trajectory, limits.velocity, limits.acceleration, limits.jerk)
    stops = time_parameterize(polyline, limits).duration
    assert motion.duration < stops
    # deviation: at most sum over a turn's corners of v |du| kappa per joint, kappa <= tau / 8
    _, accel, jerk = limits.planned()
    need = blending.turn_needs(np.abs(polyline.turns()), accel, jerk)
    shape = blending.blend_shape(motion.corner_speeds, *need)
    bound = (motion.corner_speeds * shape.duration / 8)[:, None] * np.abs(polyline.turns())
    assert on_path(trajectory, corners) <= np.linalg.norm(bound.sum(axis=0)) + 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), corners=st.integers(2, 6), joints=st.integers(1, 4),
       step=st.sampled_from([0.01, 0.3, 10.0]), repeat=st.booleans(), blend=st.booleans(),
       velocity=st.floats(0.05, 20.0), acceleration=st.floats(0.05, 20.0),
       jerk=st.one_of(st.none(), st.floats(0.1, 500.0)), spread=st.floats(1.0, 10.0))
def test_any_path_and_limits_give_a_controller_ready_motion(seed, corners, joints, step, repeat, blend, velocity,
                                                            acceleration, jerk, spread):
    rng = np.random.default_rng(seed)
    waypoints = np.cumsum(rng.normal(scale=rng.uniform(1e-4, 2.0), size=(corners, joints)), axis=0)
    if repeat:   # a repeated waypoint is no motion (and no stop of its own)
        waypoints = np.insert(waypoints, 1, waypoints[1], axis=0)
    path = densify(list(waypoints), step)
    velocities = velocity * rng.uniform(1.0, spread, joints)
    accelerations = acceleration * rng.uniform(1.0, spread, joints)
    jerks = None if jerk is None else jerk * rng.uniform(1.0, spread, joints)
    polyline = Polyline.of(path)
    limits = joint_limits(joints, velocities, accelerations, jerks)
    caps = rng.uniform(0.0, 2.0 * velocities.max(), polyline.inner_corners) if blend else None
    trajectory = Trajectory.of_points([f"j{i}" for i in range(joints)],
                                      published_points(time_parameterize(polyline, limits, caps)))
    check_controller_ready(trajectory, velocities, accelerations, jerks)
    assert np.all(trajectory.positions[0] == path[0]) and np.all(trajectory.positions[-1] == path[-1])
    if not blend:
        assert on_path(trajectory, path) < 1e-9 * (1 + np.abs(path).max())
