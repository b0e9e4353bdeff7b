import numpy as np

from fibration_ros.core.densify import densify


def test_densify_bounds_every_joint_step_and_keeps_the_waypoints():
    path = [np.array([0.0, 0.0, 0.0]), np.array([0.3, -0.12, 0.0]), np.array([0.3, -0.12, 1.0])]
    dense = densify(path, 0.05)
    assert np.abs(np.diff(dense, axis=0)).max() <= 0.05 + 1e-12
    for waypoint in path:
        assert np.isclose(dense, waypoint).all(axis=1).any()
    np.testing.assert_array_equal(dense[0], path[0])
    np.testing.assert_array_equal(dense[-1], path[-1])


def test_densify_keeps_unwrapped_angles():
    path = [np.array([3.0, 0.0]), np.array([3.4, 0.0])]   # crosses +pi: must not jump to -pi
    dense = densify(path, 0.05)
    assert dense[:, 0].max() > np.pi and np.abs(np.diff(dense[:, 0])).max() < 0.06
