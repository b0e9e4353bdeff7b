"""The troubleshooting catalogue (docs/troubleshooting.md) over real DDS: every kind of bad input is refused with
a reason the sender can see (/diagnostics 'inputs', the parameter service's reason, the ~/plan
message, or one line on stderr at start-up), and the node keeps its last good state.

One node process (the paper's 3R config) serves the module. Rows the other modules already
cover: NaN goal, goals in other frames, bowtie obstacles, obstacles in other frames and removal
of an unknown id (test_node_plan), out-of-reach goal and goal inside an obstacle (test_node_plan),
bad parameter sets such as negative link lengths or a missing obstacles_file (test_node_params).
"""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
import shapely
from ros_harness.dds import repeat_while
from ros_harness.node_process import node_executable
from ros_harness.planner_io import PlannerIO, diagnostic_values, dynamic_rings, square, wait_dynamic
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from fibration_ros.core.kinematics import joint_positions

JOINTS = ["joint1", "joint2", "joint3"]
NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def joint_states(probe):
    """A second joint state publisher, beside the io's good stream."""
    return probe.node.create_publisher(JointState, "joint_states", qos_profile_sensor_data)


def refused(io: PlannerIO, text: str) -> dict[str, str]:
    return io.inputs(lambda v: text in v["problems"])


# --------------------------------------------------------------------------- joint states

@pytest.mark.parametrize("names, positions, velocities, complaint", [
    (JOINTS, [0.1, NAN, 0.3], [], "non-finite positions"),
    (JOINTS, [0.1, 0.2, INF], [], "non-finite positions"),
    (["joint1", "joint3"], [0.1, 0.3], [], "lacks joints ['joint2']"),
    (JOINTS, [0.1, 0.2], [], "3 names but 2 positions"),
    (JOINTS, [0.1, 0.2, 0.3], [0.0, 0.0], "3 names but 2 velocity entries"),
    ([], [], [], "joint_states message is empty"),
    (JOINTS + ["joint2"], [0.1, 0.2, 0.3, 0.4], [], "names joint 'joint2' twice"),
])
def test_unusable_joint_states_are_refused_and_the_last_start_kept(io, paper, probe,
                                                                   joint_states, names,
                                                                   positions, velocities,
                                                                   complaint):
    good = str(list(paper.query.start))
    bad = repeat_while(probe, joint_states, JointState(name=names, position=positions,
                                                       velocity=velocities))
    try:
        # the good stream goes on beside the bad one: the complaint shows all the same
        values = refused(io, complaint)
    finally:
        probe.node.destroy_timer(bad)
    assert values["start"] == good
    assert json.loads(values["refused_messages"])["joint_states"] >= 1
    assert io.plan().success


def test_unknown_joints_are_ignored_and_named(io, paper):
    io.extra_joints = {"gripper": 0.7, "camera_pan": NAN}  # not ours: even NaN is no concern
    try:
        moved = list(paper.query.start)
        moved[2] += 0.1
        io.set_start(moved)
        values = io.inputs(lambda v: "gripper" in v["ignored_joints"])
        assert "camera_pan" in values["ignored_joints"]
        assert "joint_states" not in values["problems"]
    finally:
        io.extra_joints = {}
        io.set_start(paper.query.start)


# --------------------------------------------------------------------------- obstacles

GOOD = square(2.0, -2.0, 0.1)  # away from the arm and its path


@pytest.mark.parametrize("points, frame, complaint", [
    ([(0.0, 0.0), (1.0, 0.0)], "base_link", "needs at least 3 distinct points"),
    ([(0.0, 0.0), (1.0, 0.0), (1.0, 0.0)], "base_link", "needs at least 3 distinct points"),
    ([(2.0, 2.0), (2.5, 2.0), (3.0, 2.0)], "base_link", "has zero area"),
    ([(2.0, 2.0), (2.2, 2.2), (2.2, 2.0), (2.0, 2.2)], "base_link", "not a simple polygon"),
    ([(2.0, 2.0), (NAN, 2.0), (2.2, 2.2)], "base_link", "must be finite"),
    ([(2.0, 2.0), (2.2, INF), (2.2, 2.2)], "base_link", "must be finite"),
    ([(2.0, 2.0), (1.0e6, 2.0), (2.2, 2.2)], "base_link", "beyond 10000"),
    (GOOD, "tool0", "frame 'tool0'"),
])
def test_unusable_obstacles_are_refused_and_the_known_one_kept(io, paper, points, frame,
                                                              complaint):
    io.obstacle(1, GOOD)
    wait_dynamic(io, lambda rings: len(rings) == 1)
    io.obstacle(1, points, frame=frame)  # would replace obstacle 1
    assert refused(io, complaint)["dynamic_obstacles"] == "1"
    (ring,) = dynamic_rings(io.markers.messages[-1])
    assert np.allclose(ring[:4], GOOD)
    assert io.plan().success


def test_an_id_removed_twice_is_refused_the_second_time(io):
    io.obstacle(2, square(-2.0, 2.0, 0.1))
    wait_dynamic(io, lambda rings: len(rings) == 2)
    io.obstacle(2, [])
    wait_dynamic(io, lambda rings: len(rings) == 1)
    io.obstacle(2, [])
    assert refused(io, "removal of obstacle id 2: no such id")["dynamic_obstacles"] == "1"


def test_thousands_of_obstacles_are_capped_and_the_node_keeps_answering(io, paper):
    # beyond reach (the 3R arm is 2.6 m long): the cap is what is tested, not the planning
    far = [square(4.0 + 0.05 * (i % 40), 4.0 + 0.05 * (i // 40), 0.01) for i in range(2000)]
    for i, ring in enumerate(far):
        io.obstacle(1000 + i, ring)
    values = refused(io, "already 256 dynamic obstacles (max_obstacles)")
    assert values["dynamic_obstacles"] == "256"
    response = io.plan()
    assert response.success, response.message
    cleared = io.probe.call(Trigger, io.name("clear_obstacles"))
    assert cleared.success
    wait_dynamic(io, lambda rings: not rings, timeout=30)


# --------------------------------------------------------------------------- goal

@pytest.mark.parametrize("x, y, complaint", [
    (INF, 0.0, "finite"),
    (0.5, -INF, "finite"),
    (1.0e5, 1.0, "beyond 10000"),
])
def test_unusable_goals_are_refused_and_the_last_goal_kept(io, paper, x, y, complaint):
    io.set_goal(x, y)
    assert refused(io, complaint)["goal"] == str(list(paper.query.goal))
    assert io.plan().success


# --------------------------------------------------------------------------- start state

def colliding_start(scene) -> list[float]:
    """A configuration whose links cross a static obstacle (found with shapely, not the core)."""
    obstacles = shapely.union_all([o.geometry() for o in scene.obstacles])
    for q1 in np.linspace(-np.pi, np.pi, 73):
        q = np.array([q1, 0.0, 0.0])
        arm = shapely.LineString(joint_positions(scene.arm.link_lengths, q))
        if arm.intersects(obstacles):
            return [float(v) for v in q]
    raise AssertionError("no straight arm pose crosses an obstacle")


def test_a_start_in_collision_is_a_named_infeasibility_not_a_crash(io, paper):
    io.set_start(colliding_start(paper.scene))
    mark = io.infeasibility.mark()
    response = io.plan()
    assert response.message.startswith("infeasible"), response.message
    status = io.infeasibility.wait_for(after=mark)
    assert diagnostic_values(status)["reason"] == "start_in_collision"
    io.set_start(paper.query.start)
    assert io.plan().success


# --------------------------------------------------------------------------- start-up

@pytest.fixture(scope="module")
def malformed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("obstacle_files")
    files = {"yaml": "obstacles: [ {polygon: [[0, 0], [1, 0]\n",
             "list": "robot: {link_lengths: [1.0, 1.0]}\n",
             "entry": "obstacles:\n  - name: flat\n    polygon: [[0, 0], [1, 0], [1, 0]]\n",
             "misspelt": "obstacle:\n  - circle: {center: [0, 1.5], radius: 0.3}\n"}
    for name, text in files.items():
        (folder / f"{name}.yaml").write_text(text)
    return folder


@pytest.mark.parametrize("args, complaint", [
    (["-p", "link_lengths:=[1.0,-0.5,0.6]", "-p", "joint_names:=[a,b,c]"],
     "link_lengths[1] must be positive"),
    (["-p", "link_lengths:=[1.0]"], "at least 2 links"),
    (["-p", "obstacles_file:=/nonexistent/scene.yaml"], "cannot read"),
    (["-p", "base_grid:=4"], "out of range"),
    (["-p", "link_lengths:=[1.0,.nan,0.6]"], "link_lengths[1] must be finite"),
    (["-p", "link_lengths:=[1.0,0.0,0.6]"], "link_lengths[1] must be positive"),
    (["-p", "link_lengths:=[1.0,1.0]", "-p", "joint_names:=[a,b,c]"],
     "joint_names has 3 entries but there are 2 links"),
    (["-p", "lattice_cell:=0.0001"], "out of range"),
    (["-p", "planning_timeout:=.nan"], "out of range"),
    (["-p", "base_grid:=many"], "base_grid"),
    (["-p", "obstacles_file:={folder}/yaml.yaml"], "is not valid YAML"),
    (["-p", "obstacles_file:={folder}/list.yaml"], "has no 'obstacles' list"),
    (["-p", "obstacles_file:={folder}/entry.yaml"], "obstacle 'flat' needs at least 3"),
    (["-p", "obstacles_file:={folder}/misspelt.yaml"],
     "unknown key 'obstacle' in the file (did you mean 'obstacles'?)"),
])
def test_unusable_startup_parameters_exit_with_one_line(ros_install, domain_id, malformed,
                                                        args, complaint):
    args = [a.format(folder=malformed) for a in args]
    run = subprocess.run([str(node_executable()), "--ros-args", *args], capture_output=True,
                         text=True, timeout=60,
                         env=dict(ros_install.env, ROS_DOMAIN_ID=str(domain_id)))
    assert run.returncode != 0
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and complaint in lines[0], run.stderr
    assert "Traceback" not in run.stdout + run.stderr


def test_malformed_ros_arguments_end_without_a_traceback(ros_install, domain_id):
    # rcl logs its own complaint first; the node adds one line saying what it was given
    run = subprocess.run([str(node_executable()), "--ros-args", "-p"], capture_output=True,
                         text=True, timeout=60,
                         env=dict(ros_install.env, ROS_DOMAIN_ID=str(domain_id)))
    assert run.returncode == 2
    assert run.stderr.splitlines()[-1].startswith("fibration_planner: invalid arguments")
    assert "Traceback" not in run.stdout + run.stderr
