"""The installed node over real DDS: no joint state, feasible, infeasible, obstacles by id.

One node process (the paper's 3R config, as installed by colcon) serves the whole module; each
test leaves it with no dynamic obstacles and the paper's goal.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from ros_harness.node_process import installed_config
from ros_harness.planner_io import PlannerIO, diagnostic_values, square, trajectory_positions, wait_dynamic
from diagnostic_msgs.msg import DiagnosticStatus
from oracles.independent_checker import check_trajectory
from std_srvs.srv import Trigger

from fibration_ros.core.scene import Query, Scene, polygon_obstacle

JOINTS = ["joint1", "joint2", "joint3"]


@pytest.fixture(scope="module")
def io(start_node, ros_install, probe):
    start_node(installed_config(ros_install, "paper_3r.yaml"))
    return PlannerIO(probe, JOINTS)


def assert_verified(msg, scene: Scene, query: Query, max_velocity: float = 1.0):
    """The published trajectory is what a joint_trajectory_controller needs, and is free."""
    assert msg.joint_names == JOINTS
    assert msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0
    positions = trajectory_positions(msg)
    times = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                      for p in msg.points])
    assert np.all(np.diff(times) > 0), "time_from_start must increase strictly"
    assert times[0] == 0.0
    np.testing.assert_allclose(positions[0], query.start, atol=1e-12)
    assert np.all(np.array(msg.points[-1].velocities) == 0.0)
    speeds = np.abs(np.diff(positions, axis=0)) / np.diff(times)[:, None]
    # the timing keeps every verified point beside its 20 ms samples, so two points may be
    # microseconds apart, and time_from_start is rounded to 1 ns: allow that much per interval
    assert np.all(speeds <= max_velocity * (1 + 1e-6 + 2e-9 / np.diff(times)[:, None]))
    report = check_trajectory(scene, query, positions)
    assert report.ok, report.detail


def last_plan_status(io: PlannerIO, after: int):
    return io.infeasibility.wait_for(after=after)


def test_plan_before_any_joint_state_says_unknown(io):
    mark = io.infeasibility.mark()
    response = io.plan()
    assert not response.success
    assert response.message.startswith("unknown")
    assert "no joint state" in response.message
    status = last_plan_status(io, mark)
    assert status.level == DiagnosticStatus.WARN
    assert status.name == "fibration_planner: planning"
    assert status.hardware_id
    values = diagnostic_values(status)
    assert values["reason"] == "no_joint_state"
    assert {"stage", "goal", "resolution"} <= set(values)
    inputs = io.inputs(lambda v: True)
    assert inputs["start"] == "none"


def test_feasible_plan_publishes_a_verified_trajectory(io, paper):
    # joints arrive in another order, among joints of another robot: matched by name
    io.extra_joints = {"gripper": 0.7, "camera_pan": -2.0}
    io.set_start(paper.query.start)
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    assert response.message.startswith("feasible")
    msg = io.trajectories.wait_for(after=mark)
    assert_verified(msg, paper.scene, paper.query)


def test_unreachable_goal_is_proved_infeasible_with_its_stage(io, paper):
    io.set_start(paper.query.start)
    io.set_goal(3.0, 1.0)  # 3.16 m away, the arm is 2.6 m long
    io.inputs(lambda v: v["goal"] == "[3.0, 1.0]")
    mark = io.infeasibility.mark()
    response = io.plan()
    assert not response.success
    assert response.message.startswith("infeasible")
    status = last_plan_status(io, mark)
    values = diagnostic_values(status)
    assert status.level == DiagnosticStatus.ERROR
    assert values["reason"] == "goal_beyond_reach"
    assert values["stage"] == "0"
    assert values["goal"] == "[3.0, 1.0]"
    assert "base_grid=256" in values["resolution"]
    assert math.isclose(float(values["goal_distance"]), math.hypot(3.0, 1.0), rel_tol=1e-9)
    io.set_goal(*paper.query.goal)
    io.inputs(lambda v: v["goal"] == str(list(paper.query.goal)))


def test_obstacles_are_added_replaced_and_removed_by_id(io, paper):
    io.set_start(paper.query.start)
    gx, gy = paper.query.goal
    on_goal, far_away = square(gx, gy, 0.15), square(2.0, -2.0, 0.1)

    io.obstacle(7, on_goal)
    wait_dynamic(io, lambda rings: len(rings) == 1)
    response = io.plan()
    assert response.message.startswith("infeasible"), response.message
    assert "goal_in_obstacle" in response.message

    io.obstacle(7, far_away)  # same id: replaces, does not add
    wait_dynamic(io, lambda rings: len(rings) == 1 and rings[0][0] == pytest.approx(far_away[0]))
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    scene = Scene(paper.scene.arm, paper.scene.obstacles + (polygon_obstacle(far_away),))
    assert_verified(io.trajectories.wait_for(after=mark), scene, paper.query)

    io.obstacle(8, on_goal)  # a new id adds
    wait_dynamic(io, lambda rings: len(rings) == 2)
    assert io.plan().message.startswith("infeasible")

    io.obstacle(8, [])  # an empty polygon removes its id
    wait_dynamic(io, lambda rings: len(rings) == 1)
    assert io.plan().success

    io.obstacle(8, on_goal)
    # the inputs as they are now (older markers with two obstacles would match at once)
    io.inputs(lambda v: v["dynamic_obstacles"] == "2")
    cleared = io.probe.call(Trigger, io.name("clear_obstacles"))
    assert cleared.success and "removed 2 dynamic" in cleared.message
    markers = wait_dynamic(io, lambda rings: not rings)
    static = [m for m in markers.markers if m.ns == "obstacles_static"]
    assert len(static) == len(paper.scene.obstacles)  # obstacles_file's stay
    assert io.plan().success


def test_bad_inputs_are_refused_and_the_last_good_state_kept(io, paper):
    io.set_start(paper.query.start)
    on_goal = square(*paper.query.goal, 0.15)

    def refused(text):
        return io.inputs(lambda v: text in v["problems"])

    io.obstacle(3, on_goal, frame="map")
    assert refused("frame 'map'")["dynamic_obstacles"] == "0"
    io.obstacle(4, [(0.5, -2.0), (0.7, -1.8), (0.7, -2.0), (0.5, -1.8)])  # a bowtie
    assert refused("not a simple polygon")["dynamic_obstacles"] == "0"
    io.obstacle(5, [])
    refused("no such id")
    io.set_goal(float("nan"), 0.0)
    assert refused("finite")["goal"] == str(list(paper.query.goal))
    io.set_goal(1.0, 1.0, frame="tool0")
    assert refused("frame 'tool0'")["goal"] == str(list(paper.query.goal))
    assert io.plan().success
    # an accepted message clears its input's complaint
    io.set_goal(*paper.query.goal)
    io.inputs(lambda v: "goal" not in v["problems"])


def test_two_clients_share_one_goal_and_a_call_says_which_it_planned_for(io, domain_id, paper):
    """One node holds one goal, the newest of any client's: client A's call after client B's
    goal plans for B's goal, and its answer says so (the goal, its number among the goals the
    node accepted, its topic), so A can tell. Clients that need goals of their own each use a
    node of their own (one namespace per client or arm)."""
    from ros_harness.dds import Probe

    gx, gy = paper.query.goal
    other = Probe(domain_id)
    try:
        client_b = PlannerIO(other, JOINTS)
        io.set_start(paper.query.start)
        io.set_goal(gx, gy)
        io.inputs(lambda v: v["goal"] == str([gx, gy]))
        client_b.set_goal(1.0, 1.0)
        io.inputs(lambda v: v["goal"] == str([1.0, 1.0]))
        answer = io.plan().message
        assert "planned for goal [1, 1], the newest goal when this call came (goal " in answer, answer
        assert answer.split("(goal ")[1].split(",")[0].isdigit() and "from ~/goal)" in answer, answer
        number = int(answer.split("(goal ")[1].split(",")[0])
        io.set_goal(gx, gy)
        io.inputs(lambda v: v["goal"] == str([gx, gy]))
        answer = io.plan().message
        assert f"planned for goal [{gx:g}, {gy:g}], the newest goal when this call came (goal {number + 1}, " \
               "from ~/goal)" in answer, answer
    finally:
        other.close()
