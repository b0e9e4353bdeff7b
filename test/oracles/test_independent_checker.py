"""The independent checker accepts what the contract allows and rejects each way of breaking it."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from oracles.independent_checker import Clearance, check_trajectory, joint_positions

ARM = Arm((1.0, 1.0, 0.6))


def tip(q, arm=ARM):
    return tuple(joint_positions(arm.link_lengths, q)[-1])


def line(a, b, points=40):
    return np.linspace(np.asarray(a, float), np.asarray(b, float), points)


def query_for(path, arm=ARM, tolerance=0.02):
    return Query(tuple(path[0]), tip(path[-1], arm), tolerance)


# The arm sweeps joint 1 from 0 to 1 rad (folded elbow keeps the rest compact); a circle on the
# swept arc at angle 0.5 rad is missed by both end configurations but hit in between.
SWEEP = line([0.0, 0.3, 0.2], [1.0, 0.3, 0.2])
ON_ARC = circle_obstacle((0.8 * math.cos(0.5), 0.8 * math.sin(0.5)), 0.05)
FAR = circle_obstacle((-2.0, -1.0), 0.3)


def test_clean_trajectory_passes_and_reports_clearance():
    report = check_trajectory(Scene(ARM, (FAR,)), query_for(SWEEP), SWEEP)
    assert report.ok, report.detail
    # The nearest arm point to the far circle is the base region, about |(-2, -1)| - 0.3 away.
    assert 0.0 < report.min_clearance <= math.hypot(2.0, 1.0) - 0.3 + 1e-9


def test_collision_between_waypoints_is_found_even_with_only_two_points():
    scene = Scene(ARM, (ON_ARC,))
    ends = SWEEP[[0, -1]]
    assert Clearance(scene).of(ends).min() > 0.0  # both waypoints are free on their own
    report = check_trajectory(scene, query_for(ends), ends)
    assert not report.ok and "collision" in report.detail


def test_obstacle_thinner_than_sample_spacing_is_still_caught():
    # A 0.1 mm wall across the tip's arc: sampling at 2 mm could step over it, the clearance
    # bound cannot.
    angle = 0.5
    direction = np.array([math.cos(angle), math.sin(angle)])
    normal = np.array([-direction[1], direction[0]]) * 5e-5
    inner, outer = 2.3 * direction, 2.7 * direction
    wall = polygon_obstacle([inner - normal, outer - normal, outer + normal, inner + normal])
    path = line([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 3)
    report = check_trajectory(Scene(ARM, (wall,)), query_for(path), path, max_point_step=0.01)
    assert not report.ok and ("collision" in report.detail or "grazes" in report.detail)


def test_two_pi_jump_is_rejected_even_though_the_pose_is_the_same():
    path = SWEEP.copy()
    path[-1, 0] += 2 * math.pi
    report = check_trajectory(Scene(ARM, (FAR,)), query_for(SWEEP), path)
    assert not report.ok and "jumps" in report.detail


def test_wrong_start_is_rejected():
    path = SWEEP.copy()
    path[0, 1] += 1e-6
    report = check_trajectory(Scene(ARM, (FAR,)), query_for(SWEEP), path)
    assert not report.ok and "start" in report.detail


def test_stopping_short_of_the_goal_is_rejected():
    query = query_for(SWEEP, tolerance=0.02)
    short = SWEEP[:-3]  # ends a few hundredths of a radian before the goal configuration
    report = check_trajectory(Scene(ARM, (FAR,)), query, short)
    assert not report.ok and "goal" in report.detail


def test_a_joint_goal_is_met_only_within_its_tolerance_on_every_joint():
    scene, end = Scene(ARM, (FAR,)), SWEEP[-1]
    assert check_trajectory(scene, Query.joints(tuple(SWEEP[0]), tuple(end + 0.005), 0.01), SWEEP).ok
    # a whole turn away is the same pose on continuous joints: met
    assert check_trajectory(scene, Query.joints(tuple(SWEEP[0]), tuple(end + [0, 2 * math.pi, 0]), 0.01), SWEEP).ok
    report = check_trajectory(scene, Query.joints(tuple(SWEEP[0]), tuple(end + [0, 0, 0.05]), 0.01), SWEEP)
    assert not report.ok and "joint goal" in report.detail


def test_a_pose_goal_needs_the_last_link_angle_too():
    scene, end = Scene(ARM, (FAR,)), SWEEP[-1]
    x, y = tip(end)
    assert check_trajectory(scene, Query.pose(tuple(SWEEP[0]), x, y, float(end.sum()) + 0.01, 0.02, 0.02), SWEEP).ok
    report = check_trajectory(scene, Query.pose(tuple(SWEEP[0]), x, y, float(end.sum()) + 0.1, 0.02, 0.02), SWEEP)
    assert not report.ok and "pose goal" in report.detail


def test_touching_counts_as_collision_because_obstacles_are_closed():
    straight = np.zeros((2, 3))
    straight[1, 0] = 1e-3  # a tiny step, so the first configuration decides
    touching = circle_obstacle((1.0, 0.2), 0.2)  # tangent to link 1 at (1, 0)
    report = check_trajectory(Scene(ARM, (touching,)), query_for(straight), straight)
    assert not report.ok and "collision" in report.detail


def test_link_radius_thickens_the_links():
    path = line([0.0, 0.0, 0.0], [0.2, 0.0, 0.0], 5)
    near = circle_obstacle((1.0, -0.23), 0.2)  # 0.03 below link 1 at the start
    thin = Arm(ARM.link_lengths, link_radius=0.01)
    thick = Arm(ARM.link_lengths, link_radius=0.05)
    assert check_trajectory(Scene(thin, (near,)), query_for(path, thin), path).ok
    report = check_trajectory(Scene(thick, (near,)), query_for(path, thick), path)
    assert not report.ok and "collision" in report.detail


def test_holes_are_free_space():
    # A ring around the whole arm: the arm moves inside the hole and never touches the ring.
    outer = [[-4, -4], [4, -4], [4, 4], [-4, 4]]
    hole = [[-3, -3], [3, -3], [3, 3], [-3, 3]]
    ring = polygon_obstacle(outer, [hole])
    path = line([0.0, 0.0, 0.0], [2 * math.pi - 0.1, 0.0, 0.0], 60)
    assert check_trajectory(Scene(ARM, (ring,)), query_for(path), path).ok
    # Filled, the same square swallows the arm.
    solid = polygon_obstacle(outer)
    assert not check_trajectory(Scene(ARM, (solid,)), query_for(path), path).ok


def test_malformed_input_is_rejected_with_a_reason():
    scene = Scene(ARM, (FAR,))
    assert "shape" in check_trajectory(scene, query_for(SWEEP), SWEEP[:, :2]).detail
    bad = SWEEP.copy()
    bad[5, 2] = np.nan
    assert "finite" in check_trajectory(scene, query_for(SWEEP), bad).detail


@settings(max_examples=60, deadline=None)
@given(q=st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
       cx=st.floats(-2.5, 2.5), cy=st.floats(-2.5, 2.5), r=st.floats(0.05, 0.6),
       link_radius=st.sampled_from([0.0, 0.04]))
def test_clearance_agrees_with_shapely_buffers(q, cx, cy, r, link_radius):
    arm = Arm(ARM.link_lengths, link_radius=link_radius)
    circle = circle_obstacle((cx, cy), r)
    square = polygon_obstacle([[cx - r, cy - r], [cx + r, cy - r], [cx + r, cy + r], [cx - r, cy + r]])
    points = joint_positions(arm.link_lengths, q)
    links = [shapely.LineString(points[i:i + 2]) for i in range(arm.n)]
    for obstacle, shape in ((circle, shapely.Point(cx, cy)), (square, square.geometry())):
        value = Clearance(Scene(arm, (obstacle,))).of(np.array([q]))[0]
        grow = r if obstacle is circle else 0.0
        expected = min(shape.distance(link) for link in links) - grow - link_radius
        assert value == pytest.approx(expected, abs=1e-9)
