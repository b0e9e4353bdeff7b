import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fibration_ros.core.kinematics import (chain_reach, damped_pseudo_inverse, det_j, joint_positions,
                                      link_displacement_bounds, point_jacobian, tip_position)


def test_forward_kinematics_of_a_known_pose():
    points = joint_positions([1.0, 1.0, 0.6], [math.pi / 2, -math.pi / 2, math.pi])
    np.testing.assert_allclose(points, [[0, 0], [0, 1], [1, 1], [0.4, 1]], atol=1e-12)


def test_forward_kinematics_broadcasts_over_configurations():
    q = np.random.default_rng(0).uniform(-3, 3, (7, 4))
    batch = joint_positions([1, 0.5, 0.3, 0.2], q)
    assert batch.shape == (7, 5, 2)
    np.testing.assert_allclose(batch[3], joint_positions([1, 0.5, 0.3, 0.2], q[3]))


def test_det_j_sign_is_the_elbow_branch():
    assert det_j(1.0, 0.8, 0.5) > 0 > det_j(1.0, 0.8, -0.5)
    assert det_j(1.0, 0.8, 0.0) == 0.0
    assert math.isclose(det_j(1.0, 0.8, math.pi / 2), 0.8)


def test_det_j_equals_the_2r_jacobian_determinant():
    q = np.array([0.4, 1.1])
    assert math.isclose(np.linalg.det(point_jacobian([1.0, 0.8], q, 2)), det_j(1.0, 0.8, q[1]))


@given(st.lists(st.floats(-3.2, 3.2), min_size=5, max_size=5))
def test_jacobian_matches_finite_differences(q):
    lengths, q = [1.0, 0.7, 0.5, 0.3, 0.2], np.array(q)
    for links in (2, 4, 5):
        jacobian = point_jacobian(lengths, q, links)
        eps = 1e-6
        numeric = np.stack([(joint_positions(lengths, q + eps * np.eye(5)[i])[links]
                             - joint_positions(lengths, q - eps * np.eye(5)[i])[links]) / (2 * eps)
                            for i in range(links)], axis=1)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-6)


def test_damped_pseudo_inverse_solves_small_steps():
    lengths, q = [1.0, 0.7, 0.5], np.array([0.3, 0.9, -0.4])
    step = damped_pseudo_inverse(point_jacobian(lengths, q, 3), 1e-4) @ np.array([1e-4, -2e-4])
    moved = tip_position(lengths, q + step) - tip_position(lengths, q)
    np.testing.assert_allclose(moved, [1e-4, -2e-4], atol=1e-7)


def test_chain_reach():
    np.testing.assert_allclose(chain_reach([1, 2, 3]), [[1, 3, 6], [0, 2, 5], [0, 0, 3]])


@settings(max_examples=50)
@given(st.lists(st.floats(-3.2, 3.2), min_size=4, max_size=4),
       st.lists(st.floats(-0.5, 0.5), min_size=4, max_size=4))
def test_no_point_of_a_link_moves_farther_than_its_displacement_bound(q, dq):
    lengths, q, dq = np.array([1.0, 0.7, 0.5, 0.3]), np.array(q), np.array(dq)
    bounds = link_displacement_bounds(lengths, dq)
    t = np.linspace(0, 1, 41)[:, None]
    s = np.linspace(0, 1, 11)
    path = joint_positions(lengths, q + t * dq)           # (41, 5, 2)
    for k in range(4):
        link_points = path[:, k, None] + s[None, :, None] * (path[:, k + 1, None] - path[:, k, None])
        moved = np.linalg.norm(link_points - link_points[:1], axis=-1).max()
        assert moved <= bounds[k] + 1e-9
