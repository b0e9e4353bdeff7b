"""~/occupancy_grid messages to the core's grid, without DDS: the origin's yaw and the cells
read as the message holds them (row-major, row 0 at the origin), an empty frame taken as the
base frame, and each malformed field refused naming it; grids that differ only in their stamp
are one obstacle set."""
from __future__ import annotations

import math

import numpy as np
import pytest
from ros_harness.grids import grid_message

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.input_state import InputState
from fibration_ros.ros.occupancy_messages import grid_from_message
from fibration_ros.ros.settings import settings_from_parameters

PARAMETERS = {"link_lengths": [1.0, 1.0, 0.6], "joint_names": None, "link_radius": 0.0, "base_frame": "base_link",
              "obstacles_file": "", "goal": None, "goal_tolerance": 0.02, "base_grid": 256, "lattice_cell": 0.04,
              "fiber_samples": 64, "search_step": 0.05, "auto_replan": False, "max_joint_velocity": 1.0,
              "obstacles_durability": "volatile", "planning_timeout": 5.0, "max_obstacles": 256}
DATA = np.array([[0, 100, -1], [50, 0, 0]], dtype=np.int8)


def test_the_cells_and_the_yaw_are_read_as_the_message_holds_them():
    grid = grid_from_message(grid_message(DATA, 0.25, (1.0, -2.0, 0.7)), "base_link")
    assert (grid.width, grid.height, grid.resolution) == (3, 2, 0.25)
    assert math.isclose(grid.origin_yaw, 0.7, abs_tol=1e-12) and (grid.origin_x, grid.origin_y) == (1.0, -2.0)
    assert np.array_equal(grid.data, DATA)
    # the centre of cell (row 0, column 1) lies half a cell along the grid's turned x and y axes
    centre = grid.to_plane(np.array([1.5, 0.5]))
    expected = np.array([1.0, -2.0]) + 0.25 * np.array([1.5 * math.cos(0.7) - 0.5 * math.sin(0.7),
                                                        1.5 * math.sin(0.7) + 0.5 * math.cos(0.7)])
    assert np.allclose(centre, expected)
    assert grid_from_message(grid_message(DATA, 0.25, (0.0, 0.0, 0.0), frame=""), "base_link") == \
        grid_from_message(grid_message(DATA, 0.25, (0.0, 0.0, 0.0)), "base_link")


@pytest.mark.parametrize("change, complaint", [
    ({"frame": "odom"}, "in frame 'odom'"),
    ({"height": 3}, "has 6 values but width x height is 3 x 3"),
    ({"width": 0}, "width must be a positive whole number"),
    ({"resolution": float("inf")}, "resolution must be finite"),
    ({"resolution": -0.1}, "resolution must be positive"),
    ({"data": np.array([[0, 101, 0], [0, 0, 0]])}, "outside -1..100"),
])
def test_malformed_grids_are_refused_naming_the_field(change, complaint):
    data = change.get("data", DATA)
    msg = grid_message(np.clip(data, -128, 127), change.get("resolution", 0.25), (0.0, 0.0, 0.0),
                       frame=change.get("frame", "base_link"), width=change.get("width"), height=change.get("height"))
    with pytest.raises(InputError, match=complaint):
        grid_from_message(msg, "base_link")


def test_a_grid_equal_to_the_one_held_is_no_new_obstacle_set():
    state = InputState(settings_from_parameters(PARAMETERS))
    first = grid_message(DATA, 0.25, (0.0, 0.0, 0.0), stamp_sec=1)
    assert state.set_grid(grid_from_message(first, "base_link"), first.header.stamp)
    again = grid_message(DATA, 0.25, (0.0, 0.0, 0.0), stamp_sec=2)
    assert not state.set_grid(grid_from_message(again, "base_link"), again.header.stamp)
    snapshot = state.snapshot()
    assert (snapshot.obstacles_revision, snapshot.obstacles_stamp) == (1, "1.000000000")
    assert snapshot.occupancy.unknown_space.value == "two_sided" and snapshot.occupancy.occupied_threshold == 65
