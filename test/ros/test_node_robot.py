"""The node's arm from its parameters (node_robot), without DDS: URDF or link_lengths with
joint_limits_*, velocity limits per joint, refusals that name the value; and trajectory
messages in the URDF's angles with accelerations."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.robot import robot_from_parameters
from fibration_ros.ros.settings import settings_from_parameters
from fibration_ros.ros.trajectory_message import trajectory_to_msg
from fibration_ros.core.result import Trajectory
from fibration_ros.core.scene import SceneError
from fibration_ros.core.urdf_arm import arm_from_urdf
from repo_paths import CONFIG

URDF = (CONFIG / "planar_5r.urdf").read_text()
PARAMETERS = {"link_lengths": [1.0, 1.0, 0.6], "joint_names": None, "link_radius": 0.0,
              "base_frame": "base_link", "obstacles_file": "", "goal": None,
              "goal_tolerance": 0.02, "base_grid": 256, "lattice_cell": 0.04,
              "fiber_samples": 64, "search_step": 0.05, "auto_replan": False,
              "max_joint_velocity": 1.3, "max_joint_acceleration": 2.5,
              "obstacles_durability": "volatile", "planning_timeout": 5.0, "max_obstacles": 256,
              "joint_limits_lower": None, "joint_limits_upper": None, "robot_description": "",
              "tip_frame": ""}


def test_without_a_urdf_the_parameters_define_the_arm():
    robot = robot_from_parameters(dict(PARAMETERS, joint_limits_lower=[-1.0, -math.inf, -2.0],
                                       joint_limits_upper=[1.0, math.inf, 0.5]))
    assert robot.arm.joint_limits == ((-1.0, 1.0), None, (-2.0, 0.5))
    assert robot.velocity_limits == (1.3, 1.3, 1.3) and robot.max_joint_acceleration == 2.5
    assert robot.joint_offsets == (0.0, 0.0, 0.0)
    assert robot_from_parameters(dict(PARAMETERS, joint_limits_lower=[],
                                      joint_limits_upper=[])).arm.joint_limits == (None,) * 3


@pytest.mark.parametrize("lower, upper, reason", [
    ([-1.0, -1.0], [1.0, 1.0], "need one entry per joint (3), got 2 and 2"),
    ([-1.0, -1.0, -1.0], None, "got 3 and 0"),
    ([-1.0, 1.0, -1.0], [1.0, 1.0, 1.0], "joint_limits[1] is [1.0, 1.0]"),
    ([-1.0, -math.inf, -1.0], [1.0, 2.0, 1.0], "limited on both sides or continuous"),
    ([-1.0, math.nan, -1.0], [1.0, 2.0, 1.0], "joint_limits[1] is [nan, 2.0]"),
])
def test_bad_joint_limits_are_refused_naming_the_entry(lower, upper, reason):
    with pytest.raises(InputError) as error:
        settings_from_parameters(dict(PARAMETERS, joint_limits_lower=lower,
                                      joint_limits_upper=upper))
    assert reason in str(error.value)


def test_a_urdf_defines_the_arm_with_the_smaller_velocity_limits():
    robot = robot_from_parameters(dict(PARAMETERS, robot_description=URDF, tip_frame="tool0",
                                       link_radius=0.02))
    assert robot.arm.joint_names == ("joint1", "joint2", "joint3", "joint4", "joint5")
    assert robot.arm.link_lengths == pytest.approx((1.0, 1.0, 0.8, 0.6, 0.4))
    assert robot.arm.link_radius == 0.02
    assert robot.arm.joint_limits[0] == (-2.9, 2.9)
    # the URDF says 1.0, 1.2, 1.5, 2.0, 2.5 rad/s; max_joint_velocity 1.3
    assert robot.velocity_limits == (1.0, 1.2, 1.3, 1.3, 1.3)
    assert "base_link -> tool0" in robot.source


def test_a_non_planar_urdf_is_refused_naming_the_joint():
    prismatic = URDF.replace('<joint name="joint2" type="revolute">',
                             '<joint name="joint2" type="prismatic">')
    with pytest.raises(SceneError, match=r"robot_description: joint 'joint2' is prismatic"):
        robot_from_parameters(dict(PARAMETERS, robot_description=prismatic))
    with pytest.raises(SceneError, match=r"more than 4194304"):
        robot_from_parameters(dict(PARAMETERS, robot_description=URDF + " " * (4 << 20)))
    with pytest.raises(InputError, match=r"tip_frame 'hand' is not a link"):
        settings_from_parameters(dict(PARAMETERS, robot_description=URDF, tip_frame="hand"))


def test_max_joint_jerk_is_one_value_or_one_per_joint():
    assert robot_from_parameters(PARAMETERS).max_joint_jerk is None
    for value, limits in ((None, None), ([], None), (7.0, (7.0,) * 3), ([2.0], (2.0,) * 3),
                          ([1.0, 2.0, 3.0], (1.0, 2.0, 3.0)), (5, (5.0,) * 3)):
        assert robot_from_parameters(dict(PARAMETERS, max_joint_jerk=value)).max_joint_jerk == limits
    for value, reason in (([1.0, 2.0], "one value or one per joint (3), got 2"), (0.0, "positive finite"),
                          ([1.0, math.inf, 2.0], "positive finite"), ("x", "positive finite"), (True, "positive")):
        with pytest.raises(SceneError, match=re.escape(reason)):
            robot_from_parameters(dict(PARAMETERS, max_joint_jerk=value))
    with pytest.raises(InputError, match="max_joint_jerk"):
        settings_from_parameters(dict(PARAMETERS, max_joint_jerk=[-1.0]))


def test_trajectory_messages_are_in_the_urdfs_angles_with_accelerations():
    urdf = URDF.replace('<origin xyz="1 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>\n'
                        '    <limit lower="-2.6" upper="2.6" velocity="1.2"',
                        '<origin xyz="1 0 0" rpy="0 0 0.4"/>\n    <axis xyz="0 0 1"/>\n'
                        '    <limit lower="-2.6" upper="2.6" velocity="1.2"')
    robot = robot_from_parameters(dict(PARAMETERS, robot_description=urdf))
    assert robot.joint_offsets == pytest.approx(arm_from_urdf(urdf, "base_link").joint_offsets)
    assert robot.joint_offsets[1] == pytest.approx(0.4)
    start = robot.to_planner([0.1, 0.2, 0.3, 0.4, 0.5])
    assert start == pytest.approx((0.1, 0.6, 0.3, 0.4, 0.5))
    positions = np.array([start, np.add(start, 0.3)])
    trajectory = Trajectory.timed(robot.arm.joint_names, positions, robot.velocity_limits,
                                  robot.max_joint_acceleration)
    msg = trajectory_to_msg(trajectory, "base_link", robot.joint_offsets)
    assert list(msg.points[0].positions) == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    assert list(msg.points[-1].positions) == pytest.approx([0.4, 0.5, 0.6, 0.7, 0.8])
    accelerations = np.array([list(p.accelerations) for p in msg.points])
    assert accelerations.shape == (len(msg.points), 5)
    # the acceleration limit is reached and kept (the motion is planned 0.01 % inside it)
    assert 2.5 * (1 - 1e-3) <= np.abs(accelerations).max() <= 2.5
    assert not any(msg.points[0].velocities) and not any(msg.points[-1].velocities)


def test_trajectories_beyond_the_limits_are_found_by_joint():
    robot = robot_from_parameters(dict(PARAMETERS, joint_limits_lower=[-1.0, -math.inf, -0.5],
                                       joint_limits_upper=[1.0, math.inf, 0.5]))
    inside = np.array([[-1.0, 7.0, 0.5], [1.0, -9.0, -0.5]])
    assert robot.outside_limits(inside) == []
    assert robot.outside_limits(inside + [0.0, 0.0, 1e-6]) == ["joint3"]
    assert robot.outside_limits(np.array([[-1.1, 0.0, 0.6]])) == ["joint1", "joint3"]
