"""The node's message conversions and parameter validation, without DDS."""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Point32, PointStamped, PolygonInstanceStamped
from sensor_msgs.msg import JointState

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.obstacle_messages import obstacle_from_polygon
from fibration_ros.ros.settings import settings_from_parameters
from fibration_ros.ros.start_and_goal import goal_from_point, start_from_joint_state
from fibration_ros.ros.trajectory_message import trajectory_to_msg
from fibration_ros.ros.package_paths import resolve_path
from fibration_ros.core.result import Trajectory

PARAMETERS = {"link_lengths": [1.0, 1.0, 0.6], "joint_names": None, "link_radius": 0.0,
              "base_frame": "base_link",
              "obstacles_file": "package://fibration_ros/config/paper_3r_scenario.yaml",
              "goal": None, "goal_tolerance": 0.02, "base_grid": 256, "lattice_cell": 0.04,
              "fiber_samples": 64, "search_step": 0.05, "auto_replan": False,
              "max_joint_velocity": 1.0, "obstacles_durability": "volatile",
              "planning_timeout": 5.0, "max_obstacles": 256}


def test_joint_states_are_matched_by_name():
    msg = JointState(name=["gripper", "j3", "j1", "j2"], position=[9.0, 0.3, 0.1, 0.2])
    assert start_from_joint_state(msg, ["j1", "j2", "j3"]) == (0.1, 0.2, 0.3)


@pytest.mark.parametrize("msg, complaint", [
    (JointState(name=["j1", "j2"], position=[0.1, 0.2]), "lacks joints ['j3']"),
    (JointState(name=["j1", "j2", "j3"], position=[0.1, 0.2]), "3 names but 2 positions"),
    (JointState(name=["j1", "j2", "j3"], position=[0.1, float("nan"), 0.3]), "non-finite"),
])
def test_unusable_joint_states_are_refused(msg, complaint):
    with pytest.raises(InputError, match=complaint.replace("[", r"\[").replace("]", r"\]")):
        start_from_joint_state(msg, ["j1", "j2", "j3"])


def polygon(points, frame="base_link", key=4):
    msg = PolygonInstanceStamped()
    msg.header.frame_id = frame
    msg.polygon.id = key
    msg.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in points]
    return msg


def test_polygons_become_obstacles_and_empty_ones_removals():
    key, obstacle = obstacle_from_polygon(polygon([(0, 0), (1, 0), (1, 1)], frame=""), "base_link")
    assert key == 4 and obstacle.geometry().area == pytest.approx(0.5)
    assert obstacle_from_polygon(polygon([]), "base_link") == (4, None)
    with pytest.raises(InputError, match="frame 'map'"):
        obstacle_from_polygon(polygon([(0, 0), (1, 0), (1, 1)], frame="map"), "base_link")
    with pytest.raises(InputError, match="at least 3 distinct points"):
        obstacle_from_polygon(polygon([(0, 0), (1, 0)]), "base_link")


def test_goals_must_be_finite_and_in_the_base_frame():
    msg = PointStamped()
    msg.point.x, msg.point.y, msg.point.z = 1.0, -2.0, 5.0
    assert goal_from_point(msg, "base_link") == (1.0, -2.0)
    msg.point.x = float("inf")
    with pytest.raises(InputError, match="finite"):
        goal_from_point(msg, "base_link")


def test_trajectory_messages_have_strictly_increasing_times():
    positions = np.array([[0.0, 0.0], [0.5, 0.1], [0.5, 0.4], [1.0, 0.4]])
    trajectory = Trajectory.timed(("a", "b"), positions, max_joint_velocity=2.0)
    msg = trajectory_to_msg(trajectory, "base_link")
    times = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points]
    # the timing is time-optimal under acceleration limits now (test_timing pins its values)
    assert times == [round(t * 1e9) for t in trajectory.time_from_start] and times[0] == 0
    assert all(b > a for a, b in zip(times, times[1:]))
    assert msg.joint_names == ["a", "b"] and list(msg.points[-1].velocities) == [0.0, 0.0]
    assert msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0


def test_settings_load_the_static_obstacles_of_the_packaged_scenario():
    settings = settings_from_parameters(PARAMETERS)
    assert settings.arm.joint_names == ("joint1", "joint2", "joint3")
    assert len(settings.static_obstacles) == 4
    assert resolve_path("package://fibration_ros/config/paper_3r.yaml").is_file()


@pytest.mark.parametrize("change, complaint", [
    ({"goal": [1.0, 2.0, 3.0]}, "goal must be"),
    ({"obstacles_durability": "sometimes"}, "obstacles_durability must be one of"),
    ({"obstacles_file": "package://no_such_package/x.yaml"}, "cannot resolve"),
    ({"joint_names": ["a", "b"]}, "joint_names has 2 entries"),
    ({"base_grid": 4}, "base_grid"),
])
def test_settings_refuse_what_cannot_work(change, complaint):
    with pytest.raises(ValueError, match=complaint):
        settings_from_parameters(dict(PARAMETERS, **change))
