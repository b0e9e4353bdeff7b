"""The node's input state: whether joint states left the plan (``deviation``)."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.densify import densify
from fibration_ros.planner.recheck import ON_TRAJECTORY_RAD
from fibration_ros.ros.input_state import deviation

PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])


def test_a_limited_joint_a_turn_away_is_off_the_plan():
    """deviation decides whether joint states left the plan: a limited joint a turn away is
    another configuration (outside its limits), a continuous one is the same pose."""
    dense = densify(PATH, ON_TRAJECTORY_RAD / 2)   # as the node densifies its reference
    turned = (1.0, 0.5 - 2 * np.pi)
    assert deviation(dense, turned) < 1e-9
    assert deviation(dense, turned, limited=np.array([False, True])) > np.pi
