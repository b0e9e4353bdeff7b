"""The installed node over real DDS with pose goals (~/goal_pose) and joint goals (~/goal_joints):
verified trajectories ending inside the goal's tolerances, proofs naming the goal kind, refused
quaternions and joint lists with the reason, markers for each kind, the newest goal of any kind
being the goal."""
from __future__ import annotations

import math

import numpy as np
import pytest
from ros_harness.node_process import installed_config
from ros_harness.planner_io import PlannerIO, diagnostic_values, trajectory_positions
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query
from oracles.independent_checker import Clearance

JOINTS = ["joint1", "joint2", "joint3"]
START = (0.3, 1.2, 0.5)
POSE = (-0.4155, 0.2873, -1.9831)              # ../shared/targets/goal_pose_paper_3r.yaml
GOAL_JOINTS = (-1.6765, -1.7403, 0.7555)        # config/paper_3r_goal_joints_scenario.yaml


class GoalIO(PlannerIO):
    def __init__(self, probe):
        super().__init__(probe, JOINTS)
        self._pose = probe.publisher(PoseStamped, self.node + "/goal_pose")
        self._joints = probe.publisher(JointState, self.node + "/goal_joints")

    def set_pose(self, x, y, theta=None, quaternion=None, frame="base_link"):
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        qx, qy, qz, qw = quaternion or (0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2))
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = float(qx), float(qy), float(qz), float(qw)
        self._pose.publish(msg)

    def set_joints(self, names, positions):
        self._joints.publish(JointState(name=list(names), position=[float(v) for v in positions]))

    def wait_goal(self, kind, goal):
        expected = str([float(v) for v in goal])
        return self.inputs(lambda v: v.get("goal_kind") == kind and v["goal"] == expected)


@pytest.fixture(scope="module")
def io(start_node, ros_install, probe):
    start_node(installed_config(ros_install, "paper_3r.yaml"))
    io = GoalIO(probe)
    io.set_start(START)
    return io


@pytest.fixture(scope="module")
def scene(ros_install):
    return load_scenario(installed_config(ros_install, "paper_3r_scenario.yaml")).scene


def _wrap(x):
    return (np.asarray(x) + math.pi) % (2 * math.pi) - math.pi


def _tip_and_angle(q):
    lengths = np.array([1.0, 1.0, 0.6])
    phi = np.cumsum(q)
    return np.array([(lengths * np.cos(phi)).sum(), (lengths * np.sin(phi)).sum()]), phi[-1]


def test_a_pose_goal_is_planned_to_a_verified_trajectory_ending_at_the_pose(io, scene):
    theta = POSE[2]
    io.set_pose(POSE[0], POSE[1], theta)
    io.wait_goal("pose", (POSE[0], POSE[1], theta))
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    assert "planned for pose goal" in response.message
    positions = trajectory_positions(io.trajectories.wait_for(after=mark))
    np.testing.assert_allclose(positions[0], START, atol=1e-12)
    tip, angle = _tip_and_angle(positions[-1])
    assert np.linalg.norm(tip - POSE[:2]) <= 0.02
    assert abs(_wrap(angle - theta)) <= 0.02
    assert (Clearance(scene).of(positions) > 0).all()
    markers = io.markers.wait_for(lambda m: any(x.ns == "goal" and x.type == Marker.ARROW for x in m.markers))
    arrow = next(x for x in markers.markers if x.ns == "goal" and x.type == Marker.ARROW)
    assert math.isclose(arrow.points[1].x, POSE[0], abs_tol=1e-9) and math.isclose(arrow.points[1].y, POSE[1],
                                                                                   abs_tol=1e-9)
    direction = math.atan2(arrow.points[1].y - arrow.points[0].y, arrow.points[1].x - arrow.points[0].x)
    assert abs(_wrap(direction - theta)) < 1e-9


def test_a_joint_goal_is_matched_by_name_and_reached(io, scene):
    # another order, among another robot's joints
    io.set_joints(["gripper", "joint3", "joint1", "joint2"], [0.5, GOAL_JOINTS[2], GOAL_JOINTS[0], GOAL_JOINTS[1]])
    io.wait_goal("joints", GOAL_JOINTS)
    mark = io.trajectories.mark()
    status_mark = io.infeasibility.mark()
    response = io.plan()
    assert response.success, response.message
    assert "planned for joint goal" in response.message
    positions = trajectory_positions(io.trajectories.wait_for(after=mark))
    assert np.abs(_wrap(positions[-1] - np.asarray(GOAL_JOINTS))).max() <= 0.01
    assert (Clearance(scene).of(positions) > 0).all()
    status = io.infeasibility.wait_for(after=status_mark)
    assert diagnostic_values(status)["goal_kind"] == "joints"
    markers = io.markers.wait_for(lambda m: any(x.ns == "goal" and x.type == Marker.LINE_STRIP for x in m.markers))
    arm = next(x for x in markers.markers if x.ns == "goal" and x.type == Marker.LINE_STRIP)
    tip, _ = _tip_and_angle(GOAL_JOINTS)
    assert len(arm.points) == 4 and math.isclose(arm.points[-1].x, tip[0], abs_tol=1e-9)


def test_an_infeasible_pose_names_its_kind_and_rule(io):
    # the tip beside the circle about (1.45, 0.9), the last link through it
    io.set_pose(1.45 + 0.4, 0.9, 0.0)
    io.wait_goal("pose", (1.85, 0.9, 0.0))
    mark = io.infeasibility.mark()
    response = io.plan()
    assert not response.success and response.message.startswith("infeasible"), response.message
    assert "pose goal" in response.message
    status = io.infeasibility.wait_for(after=mark)
    values = diagnostic_values(status)
    assert status.level == DiagnosticStatus.ERROR
    assert values["reason"] == "goal_last_link_blocked" and values["goal_kind"] == "pose"


@pytest.mark.parametrize("quaternion, reason", [
    ((0.0, 0.0, 0.0, 0.0), "not a unit quaternion"),
    ((0.0, 0.3826834, 0.0, 0.9238795), "not a pure rotation about z"),
    ((0.2, 0.0, 0.0, 0.98), "not a pure rotation about z"),
    ((0.0, 0.0, 0.0, 2.0), "not a unit quaternion"),
])
def test_a_bad_quaternion_is_refused_with_the_reason(io, quaternion, reason):
    io.set_pose(POSE[0], POSE[1], theta=POSE[2])
    io.wait_goal("pose", (POSE[0], POSE[1], POSE[2]))
    io.set_pose(1.0, 0.0, quaternion=quaternion)
    values = io.inputs(lambda v: reason in v["problems"])
    assert "goal_pose" in values["problems"]
    assert values["goal_kind"] == "pose"   # the previous goal stays
    response = io.plan()
    assert "the newest ~/goal_pose message was refused" in response.message


def test_a_joint_goal_missing_a_joint_is_refused(io):
    io.set_joints(JOINTS, GOAL_JOINTS)
    io.wait_goal("joints", GOAL_JOINTS)
    io.set_joints(["joint1", "joint3"], [0.1, 0.2])
    values = io.inputs(lambda v: "lacks joints ['joint2']" in v["problems"])
    assert values["goal_kind"] == "joints"


def test_the_newest_goal_of_any_kind_is_the_goal(io):
    io.set_joints(JOINTS, GOAL_JOINTS)
    io.wait_goal("joints", GOAL_JOINTS)
    io.set_goal(-1.6, -1.0)
    io.inputs(lambda v: v.get("goal_kind") == "point" and v["goal"] == str([-1.6, -1.0]))
    io.set_pose(POSE[0], POSE[1], POSE[2])
    io.wait_goal("pose", POSE)


def test_the_tolerance_parameters_are_declared(io, probe):
    from rcl_interfaces.srv import GetParameters

    response = probe.call(GetParameters, io.name("get_parameters"),
                          GetParameters.Request(names=["goal_orientation_tolerance", "goal_joint_tolerance"]))
    assert [v.double_value for v in response.values] == [0.02, 0.01]


def _set_parameter(io, name, value):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    (result,) = io.probe.call(SetParameters, io.name("set_parameters"), request).results
    return result


def test_auto_replan_replans_on_each_goal_kind(io):
    """Last in the module: it leaves auto_replan on. A new pose goal and a new joint goal each
    bring a verified trajectory without a ~/plan call."""
    assert _set_parameter(io, "auto_replan", True).successful
    try:
        for publish, check in [
                (lambda: io.set_joints(JOINTS, GOAL_JOINTS),
                 lambda q: np.abs(_wrap(q - np.asarray(GOAL_JOINTS))).max() <= 0.01),
                (lambda: io.set_pose(*POSE),
                 lambda q: abs(_wrap(_tip_and_angle(q)[1] - POSE[2])) <= 0.02
                 and np.linalg.norm(_tip_and_angle(q)[0] - POSE[:2]) <= 0.02)]:
            mark = io.trajectories.mark()
            publish()
            msg = io.trajectories.wait_for(lambda m: check(trajectory_positions(m)[-1]), timeout=30.0, after=mark)
            assert check(trajectory_positions(msg)[-1])
    finally:
        _set_parameter(io, "auto_replan", False)
