"""The published motion is verified as a controller executes it: the cubic and quintic
interpolation between the points, not the points; a blend that fails is slowed until it is
certified, and the independent checker agrees."""
import numpy as np
import pytest

from fibration_ros.core.blending import Polyline
from fibration_ros.core.certified_blends import certified_motion
from fibration_ros.core.densify import densify
from fibration_ros.core.interpolation import limit_violations
from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Arm, Circle, Query, Scene
from fibration_ros.core.termination import Terminated
from fibration_ros.core.time_parameterization import joint_limits, path_limits, published_points, time_parameterize
from fibration_ros.core.verify import verify_trajectory
from fibration_ros.core.verify_interpolated import verify_interpolated

from oracles.independent_checker import check_interpolated, check_trajectory, interpolation_extremes
from repo_paths import SCENARIOS

ARM = Arm((1.0, 1.0))


def swing_scene(peak: float) -> Scene:
    """A small disk where the tip of a straight 2R arm is when joint 1 stands at ``peak``."""
    tip = joint_positions(ARM.link_lengths, np.array([peak, 0.0]))[-1]
    return Scene(ARM, (Circle((float(tip[0]), float(tip[1])), 0.02),))


def test_the_interpolation_between_points_is_verified_not_the_points():
    """Both points at pose 0, but their velocities make the cubic swing joint 1 out to 0.75 rad
    and back: the points and their chord are free, the motion a controller executes hits a disk
    at 0.5 rad (and misses one at 0.9). The quintic's accelerations alone bulge it likewise."""
    times, still = np.array([0.0, 1.0]), np.zeros((2, 2))
    velocities = np.array([[3.0, 0.0], [-3.0, 0.0]])
    scene = swing_scene(0.5)
    query = Query((0.0, 0.0), tuple(joint_positions(ARM.link_lengths, still[-1])[-1]), 0.01)
    assert verify_trajectory(scene, still).ok and check_trajectory(scene, query, still).ok
    assert not verify_interpolated(scene, times, still, velocities).all_ok
    assert not check_interpolated(scene, query, times, still, velocities).ok
    assert verify_interpolated(swing_scene(0.9), times, still, velocities).all_ok
    assert check_interpolated(swing_scene(0.9), query, times, still, velocities).ok
    # the cubic of rest states stays at 0; the quintic's equal accelerations bulge it out
    accelerations = np.array([[20.0, 0.0], [20.0, 0.0]])
    reach = float(interpolation_extremes(times, still, np.zeros((2, 2)), accelerations)["highest"][0])
    assert 0.6 < reach < 0.7
    bulged = swing_scene(0.6 * reach)
    assert verify_interpolated(bulged, times, still, np.zeros((2, 2))).all_ok
    assert not verify_interpolated(bulged, times, still, np.zeros((2, 2)), accelerations).all_ok
    assert not check_interpolated(bulged, query, times, still, np.zeros((2, 2)), accelerations).ok
    with pytest.raises(Terminated):
        verify_interpolated(scene, times, still, velocities, should_stop=lambda: True)


def test_limits_are_checked_between_points():
    """One radian in one second from rest to rest: the cubic peaks at 1.5 rad/s, the quintic
    at 1.875 rad/s, though both points are at rest."""
    times, positions = np.array([0.0, 1.0]), np.array([[0.0, 0.0], [1.0, 0.0]])
    rest = np.zeros((2, 2))
    peaks = interpolation_extremes(times, positions, rest, rest)
    assert peaks["velocity"][0] == pytest.approx(1.875)
    for velocity, broken in ((1.6, True), (1.9, False)):
        assert limit_violations(times, positions, rest, rest, -10, 10, velocity, 10.0).tolist() == [broken]
    assert limit_violations(times, positions, rest, None, -10, 10, 1.6, 10.0).tolist() == [False]
    assert limit_violations(times, positions, rest, rest, [-10, -10], [0.9, 10], 2.0, 10.0).tolist() == [True]


# the verified path of paper_5r's answer (its corners; the straight motions between them are free)
PAPER_5R_CORNERS = [[0.5, 0.6, 0.5, 0.4, 0.2], [-0.826329, 1.74336, 1.190502, -0.356546, 0.561627],
                    [-1.464609, 2.71222, 1.948785, 0.34591, 0.852224],
                    [-1.707985, 3.707653, 1.840652, 0.206383, 0.129899],
                    [-1.804194, 4.224353, 1.652234, -0.059601, -0.385342]]


def test_a_blend_that_fails_is_slowed_until_it_is_certified():
    scenario = load_scenario(SCENARIOS / "paper_5r.yaml")
    scene = scenario.scene
    path = densify([np.array(c) for c in PAPER_5R_CORNERS], 0.05)
    assert verify_trajectory(scene, path).ok
    query = Query(tuple(path[0]), tuple(joint_positions(scene.arm.link_lengths, path[-1])[-1]), 0.01)
    limits = joint_limits(5, 1.0, 2.0)
    polyline = Polyline.of(path)
    top = path_limits(polyline, *limits.planned())[0]
    fastest = np.minimum(top[:-1], top[1:])
    fast = published_points(time_parameterize(polyline, limits, fastest), scene.arm.lower, scene.arm.upper)
    assert not check_interpolated(scene, query, fast.times, fast.positions, fast.velocities, fast.accelerations).ok
    points, report = certified_motion(scene, path, limits, caps=fastest)
    assert report.blended == report.corners == 3 and report.rounds > 1
    assert check_interpolated(scene, query, points.times, points.positions, points.velocities, points.accelerations).ok
    assert check_trajectory(scene, query, points.positions).ok
    assert time_parameterize(polyline, limits).duration * 0.9 > points.times[-1] > fast.times[-1]
