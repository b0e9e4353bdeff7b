"""remaining_path: what is left of a trajectory for the arm where it is (the part the node
re-verifies before it keeps a trajectory), checked on real geometry with the core's verifier."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.densify import densify
from fibration_ros.ros.inputs import START_DEVIATION_RAD, deviation, remaining_path
from fibration_ros.core.scene import Arm, Scene, circle_obstacle
from fibration_ros.core.verify import verify_trajectory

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
    assert remaining_path(PATH, turned, joint_limits=(None, (-7.0, 7.0))) is None


def test_a_limited_joint_a_turn_away_is_off_the_plan():
    """deviation decides whether joint states left the plan: a limited joint a turn away is
    another configuration (outside its limits), a continuous one is the same pose."""
    dense = densify(PATH, START_DEVIATION_RAD / 2)   # as the node densifies its reference
    turned = (1.0, 0.5 - 2 * np.pi)
    assert deviation(dense, turned) < 1e-9
    assert deviation(dense, turned, joint_limits=(None, (-7.0, 7.0))) > np.pi
