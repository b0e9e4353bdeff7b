"""A found path made the answer's trajectory: verified as the controller executes it (cubic
and quintic interpolation), within per-joint velocity, acceleration and jerk limits between its
points, its corners blended."""
import numpy as np

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.verify import verify_trajectory
from fibration_ros.planner import FibrationPlanner

from oracles.independent_checker import check_interpolated, check_trajectory, interpolation_extremes
from repo_paths import SCENARIOS


def test_planned_trajectories_are_verified_as_executed_within_per_joint_limits():
    scenario = load_scenario(SCENARIOS / "paper_5r.yaml")
    velocity, acceleration, jerk = [0.8, 0.6, 1.0, 1.5, 2.0], [1.0, 0.5, 2.0, 3.0, 4.0], [4.0, 2.0, 20.0, 30.0, 50.0]
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=30.0, max_joint_velocity=velocity,
                                                   max_joint_acceleration=acceleration, max_joint_jerk=jerk)
    trajectory = result.trajectory
    t, q, v, a = trajectory.time_from_start, trajectory.positions, trajectory.velocities, trajectory.accelerations
    assert np.all(q[0] == scenario.query.start) and not v[-1].any() and not a[-1].any()
    report = check_interpolated(scenario.scene, scenario.query, t, q, v, a)
    assert report.ok, report.detail
    assert verify_trajectory(scenario.scene, q).ok and check_trajectory(scenario.scene, scenario.query, q).ok
    peaks = interpolation_extremes(t, q, v, a)
    for name, limit in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
        assert np.all(peaks[name] <= limit), name
    assert trajectory.corners["blended"] == trajectory.corners["corners"] > 0
    assert result.message.startswith(f"feasible: verified trajectory of {len(q)} points")


def test_the_termination_condition_stops_the_blends_certification_too():
    """The answer's stop (the deadline's, with its grace) reaches past the polyline's
    verification into the certification of the blends: a stop that comes once the polyline is
    verified ends the step with Terminated, not with an answer certified past it."""
    import pytest

    from fibration_ros.core.termination import Terminated
    from fibration_ros.core.time_parameterization import joint_limits
    from fibration_ros.core.verify import ArmChecker
    from fibration_ros.planner.trajectory_step import verified_answer

    scenario = load_scenario(SCENARIOS / "paper_5r.yaml")
    scene, query = scenario.scene, scenario.query
    path = FibrationPlanner(scene).plan(query, time_budget=30.0).trajectory.positions
    limits = joint_limits(scene.arm.n, 1.0, 1.0)
    timings: dict = {}
    answer = verified_answer(scene, ArmChecker(scene), path, query, limits, 0.05, timings, margin=0.0)
    assert answer is not None and answer.trajectory.corners["corners"] > 0
    timings = {}
    with pytest.raises(Terminated):
        verified_answer(scene, ArmChecker(scene), path, query, limits, 0.05, timings,
                        lambda: "verify" in timings, margin=0.0)
    assert "verify" in timings and "timing" in timings
