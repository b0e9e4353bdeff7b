"""FibrationPlanner.replan / path_repair on real scenes: a path the obstacles now block is
repaired (its answer passes the independent checker against the new obstacle set, reaches the
goal, stays inside the joint limits), and where no repair comes the full plan answers."""
from __future__ import annotations

import numpy as np
import pytest
from oracles.independent_checker import check_trajectory

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.densify import densify
from fibration_ros.search.path_repair import corners, split_at_blocked
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scene import Arm, Query, Scene, polygon_obstacle
from fibration_ros.core.verify import ArmChecker

# generous: these tests are about what the answers are, not how fast they come
BUDGET = 30.0
REPAIR_SECONDS = 5.0


def square(cx: float, cy: float, half: float):
    return polygon_obstacle([(cx - half, cy - half), (cx + half, cy - half),
                             (cx + half, cy + half), (cx - half, cy + half)])


def with_obstacles(scene: Scene, *added, arm: Arm | None = None) -> Scene:
    return Scene(arm or scene.arm, scene.obstacles + tuple(added))


def check(scene: Scene, query: Query, result) -> None:
    assert result.status is Status.FEASIBLE, result.message
    positions = result.trajectory.positions
    report = check_trajectory(scene, query, positions)
    assert report.ok, report.detail
    assert not scene.arm.outside_limits(positions.min(axis=0))
    assert not scene.arm.outside_limits(positions.max(axis=0))


@pytest.fixture(scope="module")
def planned(paper5):
    """The paper 5R answer, and a square on its tip path (past the start's arm, clear of the
    goal) that blocks it; searched along the middle three fifths, where the tip path's shape
    depends on how the answer was shortened."""
    result = FibrationPlanner(paper5.scene).plan(paper5.query, time_budget=BUDGET)
    assert result.status is Status.FEASIBLE, result.message
    path = result.trajectory.positions
    tips = joint_positions(paper5.scene.arm.link_lengths, path)[:, -1]
    for tip in tips[len(tips) // 5: 4 * len(tips) // 5: 3]:
        box = square(float(tip[0]), float(tip[1]), 0.05)
        blocked = with_obstacles(paper5.scene, box)
        split = split_at_blocked(ArmChecker(Scene(blocked.arm, (box,))), path)
        if np.hypot(*tip) > 2.0 and split is not None and split[0] > 0 \
                and np.hypot(*(tip - paper5.query.goal)) > 0.5:
            return path, box
    pytest.fail("no square on the tip path blocks the path away from its ends")


def test_a_blocked_path_is_repaired_into_a_verified_trajectory(paper5, planned):
    path, box = planned
    scene = with_obstacles(paper5.scene, box)
    planner = FibrationPlanner(paper5.scene)
    planner.update_obstacles(scene.obstacles)
    result = planner.replan(paper5.query, path, BUDGET, previous_obstacles=paper5.scene.obstacles,
                            repair_seconds=REPAIR_SECONDS)
    assert result.stats["repair"]["outcome"].startswith("bridged"), result.stats["repair"]
    assert not check_trajectory(scene, paper5.query, path).ok  # it did need a repair
    check(scene, paper5.query, result)


def test_the_repair_keeps_the_limits_of_a_limited_arm(paper5, planned):
    """The same scene with every joint limited to the old path's range (plus 0.3 rad): the
    bridge's waypoints and motions stay inside."""
    path, box = planned
    limits = tuple((float(low) - 0.3, float(high) + 0.3)
                   for low, high in zip(path.min(axis=0), path.max(axis=0)))
    arm = Arm(paper5.scene.arm.link_lengths, paper5.scene.arm.joint_names, joint_limits=limits)
    before = Scene(arm, paper5.scene.obstacles)
    scene = with_obstacles(before, box)
    planner = FibrationPlanner(scene)
    result = planner.replan(paper5.query, path, BUDGET, previous_obstacles=before.obstacles,
                            repair_seconds=REPAIR_SECONDS)
    check(scene, paper5.query, result)


def test_a_path_given_a_turn_away_on_continuous_joints_is_the_same_path(paper5, planned):
    """The node passes the rest of a trajectory next to its own angles: whole turns from the
    arm's. The answer starts at the arm's angles exactly."""
    path, box = planned
    scene = with_obstacles(paper5.scene, box)
    turned = path + np.array([2 * np.pi, 0.0, -2 * np.pi, 0.0, 0.0])
    result = FibrationPlanner(scene).replan(paper5.query, turned, BUDGET,
                                            previous_obstacles=paper5.scene.obstacles,
                                            repair_seconds=REPAIR_SECONDS)
    assert result.stats["repair"]["outcome"].startswith("bridged"), result.stats["repair"]
    np.testing.assert_array_equal(result.trajectory.positions[0], paper5.query.start)
    check(scene, paper5.query, result)


def test_a_path_from_elsewhere_is_not_repaired_and_the_plan_answers(paper5, planned):
    path, box = planned
    scene = with_obstacles(paper5.scene, box)
    result = FibrationPlanner(scene).replan(paper5.query, path[5:], BUDGET, repair_seconds=REPAIR_SECONDS)
    assert result.stats["repair"]["outcome"] == "the previous path does not begin at the start"
    check(scene, paper5.query, result)


def test_a_goal_the_new_obstacle_covers_falls_back_to_the_plans_proof(paper5, planned):
    path, _ = planned
    scene = with_obstacles(paper5.scene, square(*paper5.query.goal, 0.2))
    result = FibrationPlanner(scene).replan(paper5.query, path, BUDGET, previous_obstacles=paper5.scene.obstacles,
                                            repair_seconds=0.5)
    assert result.stats["repair"]["outcome"] == "no bridge in the time given", result.stats["repair"]
    assert result.status is Status.INFEASIBLE and result.reason is Reason.GOAL_IN_OBSTACLE, result.message


# A 3R arm turning counterclockwise from pointing along +x to pointing along +y; a wall on the
# 45 degree ray, longer than the arm's reach, then cuts that way off entirely: no bridge
# around it exists, yet the arm can still turn clockwise (continuous joints) the other way round.
ARM_3R = Arm((1.0, 1.0, 1.0))
FINAL_3R = np.array([np.pi / 2 - 0.3, 0.3, 0.3])
QUERY_3R = Query((0.0, 0.0, 0.0), tuple(joint_positions(ARM_3R.link_lengths, FINAL_3R)[-1]), 0.02)
TURN = np.linspace(0.0, 1.0, 60)[:, None] * FINAL_3R
WALL = polygon_obstacle([(0.25, 0.2), (0.2, 0.25), (2.5, 2.55), (2.55, 2.5)])


@pytest.mark.parametrize("repair_seconds", [0.0, REPAIR_SECONDS])
def test_a_path_cut_off_entirely_is_answered_by_the_other_way_round(repair_seconds):
    """With no time for the repair the full plan answers; with time, the repair's tree may
    find the other way round itself. Either way the answer is a verified trajectory."""
    before, scene = Scene(ARM_3R, ()), Scene(ARM_3R, (WALL,))
    assert check_trajectory(before, QUERY_3R, TURN).ok and not check_trajectory(scene, QUERY_3R, TURN).ok
    result = FibrationPlanner(scene).replan(QUERY_3R, TURN, BUDGET, previous_obstacles=(),
                                            repair_seconds=repair_seconds)
    if repair_seconds == 0.0:
        assert result.stats["repair"]["outcome"] == "no bridge in the time given"
    check(scene, QUERY_3R, result)
    # the first joint went the other way: clockwise, past -pi/2
    assert result.trajectory.positions[:, 0].min() < -np.pi / 2


def test_densify_keeps_the_path_and_bounds_the_steps():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.3]])
    dense = densify(path, 0.1)
    assert np.abs(np.diff(dense, axis=0)).max() <= 0.1 + 1e-12
    np.testing.assert_array_equal(corners(dense), path)
