"""The arm from the robot's URDF, and joint limits, over real DDS: the node configured only by
robot_description (the packaged params file) plans and publishes a trajectory inside the joint
limits and within the velocity and acceleration limits (checked from the published points);
a URDF that is not a planar chain ends the start-up with one line naming the joint, and at run
time (topic or parameter) is refused while the last good arm stays; joint_limits_lower/upper
limit an arm without a URDF."""
from __future__ import annotations

import math
import re
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from ros_harness.node_process import NodeProcess, installed_config, node_executable
from ros_harness.planner_io import PlannerIO, trajectory_positions
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from fibration_ros.core.kinematics import joint_positions
from oracles.independent_checker import interpolation_extremes
from fibration_ros.core.urdf_arm import arm_from_urdf

URDF_JOINTS = ["joint1", "joint2", "joint3", "joint4", "joint5"]
MAX_JOINT_VELOCITY = 1.3   # below the URDF's limits of joints 3..5, above those of joints 1, 2
MAX_JOINT_ACCELERATION = 2.0
# Start and goal for the URDF arm: a goal whose path stays inside the limits even for a search
# that ignores them (the search respecting the limits arrives with the search branch).
START_5R = [0.5, 0.6, 0.5, 0.4, 0.2]
GOAL_5R = [2.5, 2.0]
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def urdf_text(ros_install) -> str:
    return Path(installed_config(ros_install, "planar_5r.urdf")).read_text()


def with_joint(urdf: str, joint: str, old: str, new: str) -> str:
    """The URDF with ``old`` replaced by ``new`` inside one joint's element."""
    pattern = re.compile(rf'(<joint name="{joint}".*?</joint>)', re.S)
    element = pattern.search(urdf).group(1)
    assert old in element
    return urdf.replace(element, element.replace(old, new))


def chain_urdf(names, lengths, yaws=None) -> str:
    """A planar serial chain, base_link -> ... -> tip, revolute joints limited to +-2 rad;
    ``yaws``: each joint's origin turned about z (the zero pose is then not straight)."""
    links = ['<link name="base_link"/>']
    parent = "base_link"
    offsets = [0.0] + list(lengths[:-1])
    for k, (name, offset, yaw) in enumerate(zip(names, offsets, yaws or [0.0] * len(names))):
        child = f"link{k + 1}"
        links.append(f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
                     f'<child link="{child}"/><origin xyz="{offset} 0 0" rpy="0 0 {yaw}"/>'
                     '<axis xyz="0 0 1"/>'
                     '<limit lower="-2" upper="2" velocity="1" effort="1"/></joint>'
                     f'<link name="{child}"/>')
        parent = child
    links.append(f'<joint name="tip_joint" type="fixed"><parent link="{parent}"/>'
                 f'<child link="tip"/><origin xyz="{lengths[-1]} 0 0"/></joint><link name="tip"/>')
    return '<?xml version="1.0"?><robot name="chain">' + "".join(links) + "</robot>"


def params_file(path, **params) -> str:
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
    return str(path)


def call(io, srv_type, service, request):
    return io.probe.call(srv_type, io.name(service), request)


def get_parameter(io, name):
    response = call(io, GetParameters, "get_parameters", GetParameters.Request(names=[name]))
    return parameter_value_to_python(response.values[0])


def set_parameter(io, name, value):
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    (result,) = call(io, SetParameters, "set_parameters", request).results
    return result


def check_trajectory(msg, lower, upper, max_velocity, max_acceleration):
    """Every published point inside the limits; velocities and accelerations, as given and as
    finite differences of the points, within theirs; at rest at both ends."""
    positions = trajectory_positions(msg)
    velocities = np.array([list(p.velocities) for p in msg.points])
    accelerations = np.array([list(p.accelerations) for p in msg.points])
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                      for p in msg.points])
    assert positions.shape == velocities.shape == accelerations.shape
    assert np.all(positions >= lower - 1e-9) and np.all(positions <= upper + 1e-9), \
        (positions.min(axis=0), positions.max(axis=0))
    assert np.all(np.abs(velocities) <= max_velocity * (1 + 1e-6))
    assert np.all(np.abs(accelerations) <= max_acceleration * (1 + 1e-6))
    assert not velocities[0].any() and not velocities[-1].any()
    dt = np.diff(times)
    assert np.all(dt > 0)
    # time_from_start is rounded to 1 ns: the differences get a matching allowance
    slack = 2e-9 / dt[:, None]
    mean_velocity = np.diff(positions, axis=0) / dt[:, None]
    assert np.all(np.abs(mean_velocity) <= max_velocity * (1 + 1e-6 + slack))
    mean_acceleration = np.diff(velocities, axis=0) / dt[:, None]
    assert np.all(np.abs(mean_acceleration) <= max_acceleration * (1 + 1e-6 + slack))
    return positions


@pytest.fixture(scope="module")
def urdf_io(start_node, ros_install, probe):
    """A node configured by the packaged URDF params file (no link_lengths, no joint_names)."""
    start_node(installed_config(ros_install, "planar_5r_urdf.yaml"), node_name="urdf_planner",
               max_joint_velocity=MAX_JOINT_VELOCITY, goal=GOAL_5R)
    io = PlannerIO(probe, URDF_JOINTS, node="/urdf_planner")
    io.set_start(START_5R)
    return io


def test_the_urdf_params_file_defines_the_arm_and_its_limits(urdf_io, ros_install):
    urdf = arm_from_urdf(urdf_text(ros_install), "base_link", "tool0")
    values = urdf_io.inputs(lambda v: "robot_description" in v["arm"])
    assert values["arm"] == "robot_description (base_link -> tool0: " \
        + ", ".join(URDF_JOINTS) + ")"
    mark = urdf_io.trajectories.mark()
    response = urdf_io.plan()
    assert response.success, response.message
    msg = urdf_io.trajectories.wait_for(after=mark)
    assert list(msg.joint_names) == URDF_JOINTS
    # per joint the smaller of the URDF's limit (1.0, 1.2, 1.5, 2.0, 2.5) and the parameter
    velocity = np.minimum(urdf.velocity_limits, MAX_JOINT_VELOCITY)
    assert velocity.tolist() == [1.0, 1.2, 1.3, 1.3, 1.3]
    positions = check_trajectory(msg, urdf.arm.lower, urdf.arm.upper, velocity,
                                 MAX_JOINT_ACCELERATION)
    assert positions[0] == pytest.approx(START_5R)
    tip = joint_positions(urdf.arm.link_lengths, positions[-1])[-1]
    assert math.dist(tip, GOAL_5R) <= 0.02
    # above every URDF limit, the parameter binds nowhere: the URDF's limits do
    result = set_parameter(urdf_io, "max_joint_velocity", 5.0)
    assert result.successful, result.reason
    mark = urdf_io.trajectories.mark()
    response = urdf_io.plan()
    assert response.success, response.message
    check_trajectory(urdf_io.trajectories.wait_for(after=mark), urdf.arm.lower, urdf.arm.upper,
                     urdf.velocity_limits, MAX_JOINT_ACCELERATION)
    assert set_parameter(urdf_io, "max_joint_velocity", MAX_JOINT_VELOCITY).successful


def test_a_start_outside_the_urdf_limits_is_not_planned_from(urdf_io):
    # joint3 at 2.8 rad is beyond the URDF's 2.6 (depends on the search branch's start check,
    # which answers infeasible / start_outside_limits; before it the node's own check keeps
    # any trajectory that leaves the limits unpublished)
    urdf_io.set_start([0.5, 0.6, 2.8, 0.4, 0.2])
    try:
        mark = urdf_io.trajectories.mark()
        response = urdf_io.plan()
        assert not response.success, response.message
        assert "start_outside_limits" in response.message or "joint3" in response.message, \
            response.message
        time.sleep(0.5)
        assert urdf_io.trajectories.mark() == mark
    finally:
        urdf_io.set_start(START_5R)


def test_a_non_planar_urdf_at_startup_exits_with_one_line_naming_the_joint(
        ros_install, domain_id, tmp_path):
    tilted = with_joint(urdf_text(ros_install), "joint3", '<axis xyz="0 0 1"/>',
                        '<axis xyz="1 0 0"/>')
    prismatic = with_joint(urdf_text(ros_install), "joint4", 'type="revolute"',
                           'type="prismatic"')
    for name, urdf, complaint in (("tilted", tilted, "joint 'joint3': axis"),
                                  ("prismatic", prismatic, "joint 'joint4' is prismatic")):
        path = params_file(tmp_path / f"{name}.yaml", robot_description=urdf,
                           base_frame="base_link")
        run = subprocess.run([str(node_executable()), "--ros-args", "--params-file", path],
                             capture_output=True, text=True, timeout=60,
                             env=dict(ros_install.env, ROS_DOMAIN_ID=str(domain_id)))
        assert run.returncode == 2, run.stdout + run.stderr
        lines = [line for line in run.stderr.splitlines() if line.strip()]
        assert len(lines) == 1, run.stderr
        assert lines[0].startswith("fibration_planner: invalid parameters: robot_description:")
        assert complaint in lines[0], lines[0]


@pytest.fixture(scope="module")
def runtime(ros_install, domain_id, probe, tmp_path_factory):
    """A node whose URDF comes from a params file and then from its robot_description topic,
    remapped so that the other nodes of this module do not hear it."""
    folder = tmp_path_factory.mktemp("runtime_urdf")
    first = chain_urdf(["shoulder", "elbow", "wrist"], [1.0, 0.8, 0.5])
    path = params_file(folder / "params.yaml", robot_description=first)
    node = NodeProcess(node_executable(), ros_install.env, domain_id,
                       ["--params-file", path, "-r", "__node:=runtime_planner",
                        "-r", "robot_description:=/runtime_description"],
                       folder / "node.log")
    io = PlannerIO(probe, ["shoulder", "elbow", "wrist"], node="/runtime_planner")
    client = probe.node.create_client(Trigger, io.name("plan"))
    try:
        assert client.wait_for_service(timeout_sec=30.0), node.output()
    finally:
        probe.node.destroy_client(client)
    topic = probe.publisher(String, "/runtime_description", LATCHED)
    yield io, topic, node
    node.stop()


def test_a_urdf_on_the_topic_replaces_the_arm(runtime):
    io, topic, _ = runtime
    io.inputs(lambda v: "shoulder, elbow, wrist" in v["arm"])
    second = chain_urdf(["hip", "knee", "ankle", "toe"], [0.9, 0.7, 0.5, 0.3])
    topic.publish(String(data=second))
    io.inputs(lambda v: v["arm"] == "robot_description (base_link -> tip: hip, knee, ankle, toe)")
    assert get_parameter(io, "robot_description") == second
    response = io.plan()
    assert "no joint state" in response.message and "hip, knee, ankle, toe" in response.message


def test_a_non_planar_urdf_at_run_time_is_refused_and_the_arm_stays(runtime):
    io, topic, node = runtime
    good = chain_urdf(["a1", "a2", "a3"], [1.0, 1.0, 0.6])
    topic.publish(String(data=good))
    io.inputs(lambda v: "a1, a2, a3" in v["arm"])
    off_plane = with_joint(good, "a2", '<origin xyz="1.0 0 0" rpy="0 0 0.0"/>',
                           '<origin xyz="1.0 0 0.2" rpy="0 0 0.0"/>')
    topic.publish(String(data=off_plane))
    values = io.inputs(lambda v: "joint 'a2': origin is off the plane" in v["problems"])
    assert "a1, a2, a3" in values["arm"]
    assert get_parameter(io, "robot_description") == good
    deadline = time.monotonic() + 5.0
    while "joint 'a2': origin is off the plane" not in node.output():
        assert time.monotonic() < deadline, node.output()
        time.sleep(0.1)
    # the same refusal for a parameter set, with the reason ros2 param set prints
    mimic = with_joint(good, "a3", "</joint>", '<mimic joint="a2"/></joint>')
    result = set_parameter(io, "robot_description", mimic)
    assert not result.successful and "joint 'a3' mimics 'a2'" in result.reason
    values = io.inputs(lambda v: "joint 'a3' mimics" in v["problems"])
    assert "a1, a2, a3" in values["arm"]
    assert get_parameter(io, "robot_description") == good
    response = io.plan()
    assert "no joint state" in response.message and "a1, a2, a3" in response.message


# --------------------------------------------------------------------------- without a URDF

LIMITED_3R = {"joint_limits_lower": [-1.0, "-.inf", -0.5],
              "joint_limits_upper": [1.5, ".inf", 1.5]}
GOAL_3R = [0.0, 2.2]


def test_joint_limit_parameters_limit_the_trajectory(start_node, ros_install, probe, paper):
    # joint names of its own: the URDF node's joint state stream has joint1..joint3 too
    names = ["limited1", "limited2", "limited3"]
    start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="limited_planner",
               goal=GOAL_3R, max_joint_acceleration=1.5, max_joint_jerk=[4.0, 6.0, 8.0], joint_names=names,
               **LIMITED_3R)
    io = PlannerIO(probe, names, node="/limited_planner")
    io.set_start(paper.query.start)
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    lower = np.array([-1.0, -np.inf, -0.5])
    upper = np.array([1.5, np.inf, 1.5])
    msg = io.trajectories.wait_for(after=mark)
    positions = check_trajectory(msg, lower, upper, 1.0, 1.5)
    # between the points too, under the controller's cubic and quintic interpolation: the joint
    # limits, the acceleration limit and max_joint_jerk, per joint
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    extremes = interpolation_extremes(times, positions, np.array([list(p.velocities) for p in msg.points]),
                                      np.array([list(p.accelerations) for p in msg.points]))
    assert np.all(extremes["lowest"] >= lower - 1e-9) and np.all(extremes["highest"] <= upper + 1e-9)
    assert np.all(extremes["acceleration"] <= 1.5 * (1 + 1e-6))
    assert np.all(extremes["jerk"] <= np.array([4.0, 6.0, 8.0]) * (1 + 1e-4))
    assert math.dist(joint_positions(paper.scene.arm.link_lengths, positions[-1])[-1],
                     GOAL_3R) <= 0.02
    # bad limits are refused with the reason, and the limits stay
    for name, value, reason in (
            ("joint_limits_lower", [-1.0, -1.0], "need one entry per joint (3), got 2 and 3"),
            ("joint_limits_upper", [1.5, math.inf, -0.6], "joint_limits[2] is [-0.5, -0.6]"),
            ("joint_limits_upper", [1.5, 2.0, 1.5], "limited on both sides or continuous"),
            ("max_joint_acceleration", 0.0, "out of range"),
            ("max_joint_jerk", [1.0, 2.0], "one value or one per joint (3), got 2"),
            ("max_joint_jerk", -1.0, "max_joint_jerk must be a positive finite number")):
        result = set_parameter(io, name, value)
        assert not result.successful and reason in result.reason, result.reason
    assert list(get_parameter(io, "joint_limits_upper")) == [1.5, math.inf, 1.5]


def test_joint_states_and_trajectories_use_the_urdfs_angles(runtime, probe):
    """A URDF whose zero pose is bent: the planner's angles differ from the URDF's by the
    joint offsets, and the node converts on the way in and out."""
    io, topic, _ = runtime
    names = ["bent1", "bent2", "bent3"]
    lengths = [1.0, 0.8, 0.5]
    urdf = chain_urdf(names, lengths, yaws=[0.0, 0.5, -0.3])
    model = arm_from_urdf(urdf, "base_link")
    assert model.joint_offsets.tolist() == pytest.approx([0.0, 0.5, -0.3])
    topic.publish(String(data=urdf))
    io.inputs(lambda v: "bent1, bent2, bent3" in v["arm"])
    start = [0.3, 0.2, 0.4]             # URDF angles, as a robot driver publishes them
    goal = joint_positions(lengths, model.to_planner([0.6, 0.0, 0.6]))[-1]
    assert set_parameter(io, "goal", [float(v) for v in goal]).successful
    bent = PlannerIO(probe, names, node="/runtime_planner")
    bent.start = start
    bent.inputs(lambda v: v["start"] != "none")
    mark = bent.trajectories.mark()
    response = bent.plan()
    assert response.success, response.message
    positions = trajectory_positions(bent.trajectories.wait_for(after=mark))
    assert positions[0] == pytest.approx(start)         # published in the URDF's angles
    assert np.all(positions >= -2.0 - 1e-9) and np.all(positions <= 2.0 + 1e-9)
    tip = joint_positions(lengths, model.to_planner(positions[-1]))[-1]
    assert math.dist(tip, goal) <= 0.02
    bent.start = None
