"""Random messages into the conversion layer: each either becomes a valid core object that says
exactly what the message said, or is refused with InputError; nothing else ever escapes (an
unexpected exception would end up in an executor thread instead of the sender's diagnostics)."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point32, PointStamped, PolygonInstanceStamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.obstacle_messages import obstacle_from_polygon
from fibration_ros.ros.settings import settings_from_parameters
from fibration_ros.ros.start_and_goal import (goal_from_point, ignored_joints,
                                               start_from_joint_state)
from fibration_ros.core.scene import MAX_COORDINATE

JOINTS = ("j1", "j2", "j3")
BASE = "base_link"
anything = st.floats(allow_nan=True, allow_infinity=True)
# float32 like Point32, with values near the limits and the usual suspects
coordinate = st.one_of(st.floats(width=32), st.sampled_from([0.0, 1.0, -1.0, 1e4, -1e4, 1e5]),
                       st.floats(-3.0, 3.0, width=32))
frames = st.sampled_from(["", BASE, "map", "base_link "])
PROFILE = settings(max_examples=300, deadline=None,
                   suppress_health_check=[HealthCheck.too_slow])


@st.composite
def joint_states(draw):
    """Mostly nearly right: the arm's joints (some maybe missing) among others, shuffled, then
    maybe an array cut short or grown, so both answers are drawn often."""
    names = draw(st.lists(st.sampled_from(JOINTS), unique=True, min_size=2))
    names += draw(st.lists(st.sampled_from(("gripper", "j1", "")), max_size=2))
    names = draw(st.permutations(names))
    position = draw(st.lists(st.one_of(st.floats(-10, 10), anything), min_size=len(names),
                             max_size=len(names)))
    velocity = draw(st.sampled_from([[], [0.0] * len(names)]))
    cut = draw(st.sampled_from(["none", "none", "position", "velocity", "names"]))
    if cut == "position":
        position = position[:-1]
    elif cut == "velocity":
        velocity = velocity + [0.0]
    elif cut == "names":
        names = []
    return JointState(name=names, position=position, velocity=velocity)


@PROFILE
@given(joint_states())
def test_joint_states_give_the_named_positions_or_a_reason(msg):
    try:
        start = start_from_joint_state(msg, JOINTS)
    except InputError as error:
        assert str(error)
        return
    # accepted: one entry per name in every array, each joint once, finite values, by name
    assert len(msg.position) == len(msg.name) and len(set(msg.name)) == len(msg.name)
    assert len(msg.velocity) in (0, len(msg.name))
    assert start == tuple(msg.position[list(msg.name).index(j)] for j in JOINTS)
    assert all(math.isfinite(v) for v in start)
    assert set(ignored_joints(msg, JOINTS)) == set(msg.name) - set(JOINTS)


@st.composite
def polygons(draw):
    msg = PolygonInstanceStamped()
    msg.header.frame_id = draw(frames)
    msg.polygon.id = draw(st.integers(-2**31, 2**31 - 1))
    points = draw(st.lists(st.tuples(coordinate, coordinate), max_size=7))
    msg.polygon.polygon.points = [Point32(x=x, y=y) for x, y in points]
    return msg


@PROFILE
@given(polygons())
def test_polygons_become_valid_obstacles_removals_or_a_reason(msg):
    try:
        key, obstacle = obstacle_from_polygon(msg, BASE)
    except InputError as error:
        assert str(error)
        return
    assert key == msg.polygon.id
    assert msg.header.frame_id in ("", BASE)
    if not msg.polygon.polygon.points:
        assert obstacle is None  # an empty polygon removes its id
        return
    shape = obstacle.geometry()
    assert shape.is_valid and shape.area > 0.0
    coordinates = np.asarray(obstacle.shell)
    assert np.all(np.isfinite(coordinates)) and np.abs(coordinates).max() <= MAX_COORDINATE
    sent = {(p.x, p.y) for p in msg.polygon.polygon.points}
    assert set(obstacle.shell) <= sent  # nothing invented, nothing moved


@PROFILE
@given(frames, anything, anything, anything)
def test_goals_are_finite_points_in_the_base_frame_or_a_reason(frame, x, y, z):
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = x, y, z
    try:
        goal = goal_from_point(msg, BASE)
    except InputError as error:
        assert str(error)
        return
    assert frame in ("", BASE) and goal == (x, y)
    assert max(abs(x), abs(y)) <= MAX_COORDINATE


GOOD = {"link_lengths": [1.0, 1.0, 0.6], "joint_names": None, "link_radius": 0.0,
        "base_frame": BASE, "obstacles_file": "", "goal": None, "goal_tolerance": 0.02,
        "base_grid": 256, "lattice_cell": 0.04, "fiber_samples": 64, "search_step": 0.05,
        "auto_replan": False, "max_joint_velocity": 1.0, "obstacles_durability": "volatile",
        "planning_timeout": 5.0, "max_obstacles": 256}
overrides = st.fixed_dictionaries({}, optional={
    "link_lengths": st.lists(anything, max_size=6),
    "joint_names": st.one_of(st.none(), st.lists(st.sampled_from(["a", "b", "c", ""]),
                                                 max_size=4)),
    "link_radius": anything,
    "goal": st.one_of(st.none(), st.lists(anything, max_size=3)),
    "goal_tolerance": anything,
    "base_grid": st.integers(-10, 5000),
    "lattice_cell": anything,
    "search_step": anything,
    "planning_timeout": anything,
    "max_joint_velocity": anything,
    "max_obstacles": st.integers(-5, 10),
    "base_frame": st.sampled_from(["", " ", BASE, "world"]),
})


@PROFILE
@given(overrides)
def test_parameter_sets_become_settings_or_a_reason(changes):
    values = dict(GOOD, **changes)
    try:
        result = settings_from_parameters(values)
    except ValueError as error:  # InputError, or the core's SceneError for the resolution
        assert str(error)
        return
    assert all(math.isfinite(v) and v > 0 for v in result.arm.link_lengths)
    assert len(result.arm.joint_names) == len(result.arm.link_lengths)
    assert result.planning_timeout > 0 and min(result.robot.velocity_limits) > 0
    assert result.goal_tolerance > 0 and result.max_obstacles >= 1
    assert result.base_frame.strip() == result.base_frame and result.base_frame
    assert result.goal is None or all(math.isfinite(v) for v in result.goal)
