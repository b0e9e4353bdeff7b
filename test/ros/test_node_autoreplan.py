"""auto_replan over real DDS on the default 5R config: replans on start, obstacles, goal."""
from __future__ import annotations

import time

import numpy as np
import pytest
from ros_harness.node_process import JOINTS_5R, installed_config
from ros_harness.blockers import blocker_on
from ros_harness.planner_io import PlannerIO, diagnostic_values, square, trajectory_positions
from diagnostic_msgs.msg import DiagnosticStatus
from oracles.independent_checker import check_trajectory

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.scene import Query, Scene, polygon_obstacle

NEW_GOAL = (-1.8, -1.9)


@pytest.fixture(scope="module")
def io(start_node, ros_install, probe):
    # a generous budget: the test is about when plans happen, not how fast they are
    start_node(installed_config(ros_install, "paper_5r.yaml"), auto_replan=True,
               planning_timeout=20.0)
    return PlannerIO(probe, JOINTS_5R)


def test_first_joint_state_plans_without_being_asked(io, paper5):
    mark = io.trajectories.mark()
    io.start = list(paper5.query.start)
    msg = io.trajectories.wait_for(after=mark, timeout=30)
    report = check_trajectory(paper5.scene, paper5.query, trajectory_positions(msg))
    assert report.ok, report.detail


def test_moving_the_arm_off_the_plan_replans_from_where_it_is(io, paper5):
    moved = list(paper5.query.start)
    moved[0] += 0.4
    mark = io.trajectories.mark()
    io.start = moved
    msg = io.trajectories.wait_for(after=mark, timeout=30)
    np.testing.assert_allclose(trajectory_positions(msg)[0], moved, atol=1e-12)


def test_a_new_goal_replans(io, paper5):
    mark = io.trajectories.mark()
    io.set_goal(*NEW_GOAL)
    msg = io.trajectories.wait_for(after=mark, timeout=30)
    positions = trajectory_positions(msg)
    tip = joint_positions(paper5.scene.arm.link_lengths, positions[-1])[-1]
    assert np.hypot(*(tip - NEW_GOAL)) <= paper5.query.goal_tolerance
    np.testing.assert_allclose(positions[0], io.start, atol=1e-12)


def test_a_burst_of_obstacles_invalidates_the_trajectory_and_gives_one_replan(io, paper5):
    old = trajectory_positions(io.trajectories.messages[-1])  # the plan now in force
    query = Query(tuple(io.start), NEW_GOAL)  # where the tests before left it
    box = blocker_on(old, paper5.scene, query)
    harmless = [square(5.0 + 0.5 * i, 5.0, 0.1) for i in range(4)]
    traj_mark, diag_mark = io.trajectories.mark(), io.infeasibility.mark()
    io.obstacle(1, box)
    for i, other in enumerate(harmless):
        io.obstacle(10 + i, other)

    # the previous test's plan reports its status after its trajectory, so that status (OK)
    # may still arrive after the mark: the warning is the first WARN
    warning = io.infeasibility.wait_for(lambda s: s.level == DiagnosticStatus.WARN,
                                        after=diag_mark, timeout=30)
    assert diagnostic_values(warning)["reason"] == "trajectory_invalidated"
    new = io.trajectories.wait_for(after=traj_mark, timeout=30)
    obstacles = tuple(polygon_obstacle(p) for p in [box] + harmless)
    scene = Scene(paper5.scene.arm, paper5.scene.obstacles + obstacles)
    report = check_trajectory(scene, query, trajectory_positions(new))
    assert report.ok, report.detail
    time.sleep(1.5)  # a second replan would have come by now
    assert io.trajectories.mark() == traj_mark + 1, "the burst should give exactly one replan"
