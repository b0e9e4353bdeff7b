"""The re-check of the last trajectory after an obstacle change: what is left of it for the arm
where it is (``remaining_path``, the part re-verified before a trajectory is kept), and the
session's verdicts (kept, invalidated, nothing to keep), on real geometry with the core's
verifier and planner."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.scene import Arm, Scene, circle_obstacle
from fibration_ros.core.verify import verify_trajectory
from fibration_ros.planner.recheck import remaining_path

PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])


def test_the_rest_starts_where_the_arm_is_and_follows_the_trajectory():
    rest = remaining_path(PATH, (1.0, 0.52))
    np.testing.assert_allclose(rest[0], (1.0, 0.52))
    assert abs(rest[1][1] - 0.52) <= 0.05 and rest[1][0] == 1.0  # a point of the 2nd segment
    np.testing.assert_allclose(rest[-1], PATH[-1])
    assert len(rest) == 3  # the first segment, behind the arm, is not in it


def test_angles_compare_modulo_two_pi_and_the_rest_starts_next_to_the_trajectory():
    rest = remaining_path(PATH, (1.0 + 2 * np.pi, 0.5 - 2 * np.pi))
    np.testing.assert_allclose(rest[0], (1.0, 0.5), atol=1e-12)


def test_an_arm_off_the_trajectory_has_nothing_left_to_keep():
    assert remaining_path(PATH, (0.5, 0.5)) is None
    assert remaining_path(PATH, (0.0, 0.06)) is None


def test_a_trajectory_passing_near_twice_is_checked_from_its_first_pass():
    there_and_back = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    rest = remaining_path(there_and_back, (0.5, 0.0))
    assert len(rest) == 5  # from the first pass on: both later waypoints, then the end


def test_an_obstacle_on_the_part_behind_the_arm_does_not_fail_the_rest():
    """A real 2R arm: a circle touched only by the trajectory's first segment."""
    arm = Arm((1.0, 1.0))
    path = np.array([[np.pi / 2, 0.0], [0.0, 0.0], [-np.pi / 2, 0.0]])
    scene = Scene(arm, (circle_obstacle((1.2, 1.2), 0.2, "behind"),))
    assert not verify_trajectory(scene, path).ok
    rest = remaining_path(path, (-0.1, 0.0))
    assert verify_trajectory(scene, rest).ok
    assert not verify_trajectory(scene, remaining_path(path, (np.pi / 2, 0.0))).ok


def test_a_limited_joint_a_turn_away_is_not_on_the_trajectory():
    turned = (1.0, 0.5 - 2 * np.pi)
    assert remaining_path(PATH, turned) is not None  # both continuous: the same pose
    assert remaining_path(PATH, turned, limited=np.array([False, True])) is None


def test_the_recheck_verifies_what_the_controller_interpolates_not_only_the_straight_motions():
    """A published motion whose cubic interpolation swings link 2 up into a new obstacle while
    the straight motions between its points stay on the x axis: the re-check invalidates it;
    with the obstacle elsewhere, or only an obstacle removed, it stays valid."""
    from fibration_ros.core.resolution import Resolution
    from fibration_ros.core.scene import Query
    from fibration_ros.planner.plan_request import PlanRequest
    from fibration_ros.planner.recheck import LastPlan, verify_rest

    arm = Arm((1.0, 1.0))
    positions = np.array([[0.0, 0.0], [0.1, 0.0]])
    # joint 2's Hermite between the points is 20 t (1 - t): up to 5 rad, through q2 = pi / 2
    motion = (np.array([0.0, 1.0]), positions, np.array([[0.0, 20.0], [0.0, -20.0]]), None)
    empty = Scene(arm, ())
    request = PlanRequest(empty, Resolution(), Query((0.0, 0.0), (2.0, 0.0), 0.5), 1.0)
    last = LastPlan(empty, positions, request, motion=motion)
    above_elbow = Scene(arm, (circle_obstacle((1.05, 0.9), 0.05, "above"),))
    assert verify_trajectory(above_elbow, positions).ok   # the straight motion misses it
    verdict, _ = verify_rest(last, None, above_elbow)
    assert not verdict.ok
    far = Scene(arm, (circle_obstacle((-1.5, -1.5), 0.05, "far"),))
    assert verify_rest(last, None, far)[0].ok
