"""auto_replan over real DDS on the default 5R config: replans on start, obstacles, goal."""
from __future__ import annotations

import time

import numpy as np
import pytest
import shapely
from conftest import (JOINTS_5R, PlannerIO, diagnostic_values, installed_config, square,
                      trajectory_positions)
from diagnostic_msgs.msg import DiagnosticStatus
from independent_checker import check_trajectory

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.kinematics import tip_path
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status
from fibration_ros.core.scene import Query, Scene, polygon_obstacle

NEW_GOAL = (-1.8, -1.9)


@pytest.fixture(scope="module")
def io(start_node, ros_install, probe):
    # a generous budget: the test is about when plans happen, not how fast they are
    start_node(installed_config(ros_install, "paper_5r.yaml"), auto_replan=True,
               planning_timeout=20.0)
    return PlannerIO(probe, JOINTS_5R)


def blocker_on(path_positions, scene: Scene, query: Query, half: float = 0.05):
    """A square on the planned tip path, clear of the arm at the start and of the goal, that
    still leaves a way round (asked of the core in-process: the test is about the node).
    Far from the base it only constrains the outer links, which keeps the detour easy."""
    tips = tip_path(scene.arm.link_lengths, path_positions)
    arm_at_start = shapely.LineString(joint_positions(scene.arm.link_lengths,
                                                      np.array(query.start)))
    for tip in tips[len(tips) // 10: 9 * len(tips) // 10: max(1, len(tips) // 20)]:
        box = square(float(tip[0]), float(tip[1]), half)
        shape = shapely.Polygon(box)
        if np.hypot(*tip) < 0.55 * scene.arm.total_length \
                or shape.distance(arm_at_start) < 0.1 \
                or shape.distance(shapely.Point(query.goal)) < 0.3:
            continue
        blocked = Scene(scene.arm, scene.obstacles + (polygon_obstacle(box),))
        # the node gets 20 s for the detour too; less made this helper flaky on a busy machine
        if FibrationPlanner(blocked).plan(query, time_budget=20.0).status is Status.FEASIBLE:
            return box
    raise AssertionError("no place for a blocking obstacle on the tip path")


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
