"""Controller-ready timing: the time-optimal motion along the verified piecewise-linear path,
checked from the published points and against the closed-form optimum."""
import math

import numpy as np
import pytest

from fibration_ros.core.densify import densify
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status, Trajectory
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import SceneError
from fibration_ros.core.timing import DEFAULT_MAX_JOINT_ACCELERATION, SAMPLE_PERIOD
from fibration_ros.core.verify import verify_trajectory

SCENARIOS = "../shared/scenarios"


def check_controller_ready(trajectory: Trajectory, path: np.ndarray, velocity, acceleration):
    """Everything a controller and the verifier need, read from the published points only."""
    t, q, qd, qdd = (trajectory.time_from_start, trajectory.positions, trajectory.velocities,
                     trajectory.accelerations)
    n = q.shape[1]
    velocity, acceleration = np.broadcast_to(velocity, (n,)), np.broadcast_to(acceleration, (n,))
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert np.all(qd[0] == 0) and np.all(qd[-1] == 0) and np.all(qdd[0] == 0) and np.all(qdd[-1] == 0)
    assert np.all(np.abs(qd) <= velocity * (1 + 1e-12)) and np.all(np.abs(qdd) <= acceleration * (1 + 1e-12))
    dt = np.diff(t)[:, None]
    assert np.all(np.abs(np.diff(q, axis=0)) / dt <= velocity * (1 + 1e-9))        # mean speeds
    assert np.all(np.abs(np.diff(qd, axis=0)) / dt <= acceleration * (1 + 1e-6))   # mean accelerations
    # the velocities are those of the positions: over a step the position moves by the mean
    # velocity up to the acceleration bound's curvature term
    drift = np.abs(np.diff(q, axis=0) - 0.5 * (qd[1:] + qd[:-1]) * dt)
    assert np.all(drift <= acceleration * dt ** 2 / 4 + 1e-12)
    assert dt.max() <= SAMPLE_PERIOD + 1e-12
    # every given point is published, in order, and the points between two given ones lie on
    # the straight segment joining them: the piecewise-linear path is the given one
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    path = path[np.concatenate([[True], steps > 1e-12])]
    where = [int(np.nonzero(np.all(q == p, axis=1))[0][0]) for p in path]
    assert where[0] == 0 and where[-1] == len(q) - 1 and np.all(np.diff(where) > 0)
    for k in range(len(path) - 1):
        a, b = path[k], path[k + 1]
        inner = q[where[k]:where[k + 1] + 1]
        share = (inner - a) @ (b - a) / ((b - a) @ (b - a))
        assert np.all(np.diff(share) > 0) and share[0] == 0 and abs(share[-1] - 1) < 1e-12
        assert np.abs(a + share[:, None] * (b - a) - inner).max() < 1e-12
    return where


@pytest.mark.parametrize("velocity, acceleration", [(1.0, 2.0), ([0.5, 1.5, 3.0], [1.0, 4.0, 0.3]),
                                                    ([math.inf, 0.2, 1.0], 2.0)])
def test_random_paths_are_timed_within_the_limits_along_the_path(velocity, acceleration):
    rng = np.random.default_rng(11)
    corners = np.cumsum(rng.normal(scale=0.6, size=(7, 3)), axis=0)
    path = densify(list(corners), 0.05)
    trajectory = Trajectory.timed(("a", "b", "c"), path, velocity, acceleration)
    where = check_controller_ready(trajectory, path, velocity, acceleration)
    # at rest at every corner (direction change), moving between them
    at_corners = [where[int(np.nonzero(np.all(path == c, axis=1))[0][0])] for c in corners]
    assert np.all(trajectory.velocities[at_corners] == 0)
    assert (np.abs(trajectory.velocities).max(axis=1) > 0).sum() > len(trajectory.positions) - len(corners) - 1


@pytest.mark.parametrize("length", [0.05, 0.3, 4.0])
def test_a_straight_path_takes_the_closed_form_optimal_time(length):
    """Rest to rest along one line: bang-bang (triangle) or trapezoid, whatever the densification."""
    direction = np.array([0.6, -0.8])
    velocity, acceleration = np.array([0.9, 0.5]), np.array([3.0, 1.2])
    speed = min(velocity / np.abs(direction))            # path speed limit: 0.625
    accel = min(acceleration / np.abs(direction))        # path acceleration limit: 1.5
    optimum = (length / speed + speed / accel if length >= speed ** 2 / accel
               else 2 * math.sqrt(length / accel))
    for points in (2, 97):   # the densified path's collinear points are no stops
        path = np.linspace([0.3, 0.1], np.array([0.3, 0.1]) + length * direction, points)
        trajectory = Trajectory.timed(("a", "b"), path, velocity, acceleration)
        assert trajectory.time_from_start[-1] == pytest.approx(optimum, rel=1e-8)
        check_controller_ready(trajectory, path, velocity, acceleration)
        peak = np.abs(trajectory.velocities).max(axis=0)
        if length >= speed ** 2 / accel:   # joint b (the binding one) reaches its limit
            assert peak[1] == pytest.approx(0.5, rel=1e-6)


def test_defaults_degenerate_paths_and_bad_limits():
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    trajectory = Trajectory.timed(("a", "b"), path, 1.0)
    # 1 rad at 1 rad/s with DEFAULT_MAX_JOINT_ACCELERATION: 1 / 1 + 1 / 2
    assert DEFAULT_MAX_JOINT_ACCELERATION == 2.0 and trajectory.time_from_start[-1] == pytest.approx(1.5)
    assert trajectory.to_dict()["accelerations"][1] == pytest.approx([2.0, 0.0])
    still = Trajectory.timed(("a", "b"), np.array([[0.1, 0.2], [0.1, 0.2]]), 1.0)
    assert len(still.positions) == 1 and still.time_from_start.tolist() == [0.0]
    for velocity, acceleration, message in [([1.0], None, "one value per joint"), (0.0, None, "positive"),
                                            (1.0, -1.0, "positive"), (math.nan, None, "positive"),
                                            (1.0, math.inf, "finite"), (1.0, [1.0, 2.0, 3.0], "per joint")]:
        with pytest.raises(SceneError, match=message):
            Trajectory.timed(("a", "b"), path, velocity, acceleration)


def test_planned_trajectories_are_controller_ready_and_still_verified():
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    planner = FibrationPlanner(scenario.scene)
    velocity, acceleration = [0.8, 0.6, 1.0, 1.5, 2.0], [1.0, 0.5, 2.0, 3.0, 4.0]
    result = planner.plan(scenario.query, time_budget=30.0, max_joint_velocity=velocity,
                          max_joint_acceleration=acceleration)
    assert result.status is Status.FEASIBLE
    trajectory = result.trajectory
    check_controller_ready(trajectory, trajectory.positions, velocity, acceleration)
    assert np.all(trajectory.positions[0] == scenario.query.start)
    assert verify_trajectory(scenario.scene, trajectory.positions).ok


def run_cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_the_cli_times_with_velocity_and_acceleration_limits():
    import json
    done = run_cli(f"{SCENARIOS}/paper_3r.yaml", "--json", "--max-joint-velocity", "0.5,0.8,1.0",
                   "--max-joint-acceleration", "0.7")
    assert done.returncode == 0, done.stderr
    trajectory = json.loads(done.stdout)["trajectory"]
    result = Trajectory(("a", "b", "c"), *(np.array(trajectory[key]) for key in
                                           ("positions", "time_from_start", "velocities", "accelerations")))
    check_controller_ready(result, result.positions, [0.5, 0.8, 1.0], 0.7)
    slow = json.loads(run_cli(f"{SCENARIOS}/paper_3r.yaml", "--json", "--max-joint-acceleration", "0.1").stdout)
    assert slow["trajectory"]["time_from_start"][-1] > trajectory["time_from_start"][-1]
    for bad in (["--max-joint-acceleration", "0"], ["--max-joint-acceleration", "1,2"],
                ["--max-joint-velocity", "nan"], ["--max-joint-velocity", "-1,1,1"], ["--max-joint-velocity", "1;2"]):
        done = run_cli(f"{SCENARIOS}/paper_3r.yaml", *bad)
        assert done.returncode == 2 and done.stdout == "" and len(done.stderr.strip().splitlines()) == 1, done.stderr


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), corners=st.integers(2, 6), joints=st.integers(1, 4),
       step=st.sampled_from([0.01, 0.05, 0.3, 10.0]), repeat=st.booleans(),
       velocity=st.floats(0.05, 20.0), acceleration=st.floats(0.05, 20.0), spread=st.floats(1.0, 10.0))
def test_any_path_and_limits_give_a_controller_ready_motion(seed, corners, joints, step, repeat, velocity,
                                                            acceleration, spread):
    rng = np.random.default_rng(seed)
    waypoints = np.cumsum(rng.normal(scale=rng.uniform(1e-4, 2.0), size=(corners, joints)), axis=0)
    if repeat:   # a repeated waypoint is no motion (and no stop of its own)
        waypoints = np.insert(waypoints, 1, waypoints[1], axis=0)
    path = densify(list(waypoints), step)
    velocities = velocity * rng.uniform(1.0, spread, joints)
    accelerations = acceleration * rng.uniform(1.0, spread, joints)
    trajectory = Trajectory.timed(tuple(f"j{i}" for i in range(joints)), path, velocities, accelerations)
    check_controller_ready(trajectory, path, velocities, accelerations)
