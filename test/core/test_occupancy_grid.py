"""The occupancy grid model: the message's fields validated with clear errors, the cells classified
by the two thresholds, and the grid's frame (origin and yaw)."""
import math

import numpy as np
import pytest

from fibration_ros.core.occupancy_grid import UnknownSpace, classify, occupancy_grid, thresholds, unknown_space
from fibration_ros.core.scene import SceneError


def test_a_grid_keeps_the_messages_fields_row_0_at_the_origin():
    grid = occupancy_grid(0.5, [1.0, -2.0, 0.3], 3, 2, [0, 100, -1, 50, 25, 65])
    assert (grid.width, grid.height, grid.resolution) == (3, 2, 0.5)
    assert (grid.origin_x, grid.origin_y, grid.origin_yaw) == (1.0, -2.0, 0.3)
    assert grid.data.dtype == np.int8 and grid.data.tolist() == [[0, 100, -1], [50, 25, 65]]
    assert not grid.data.flags.writeable
    assert grid == occupancy_grid(0.5, (1.0, -2.0, 0.3), 3, 2, bytes([0, 100, 255, 50, 25, 65]))   # int8[] as bytes
    assert grid != occupancy_grid(0.5, (1.0, -2.0, 0.3), 3, 2, [0, 100, -1, 50, 25, 66])


@pytest.mark.parametrize("fields, message", [
    ((0.1, [0, 0, 0], 3, 2, [0] * 5), "has 5 values but width x height is 3 x 2 = 6"),
    ((0.0, [0, 0, 0], 1, 1, [0]), "resolution must be positive"),
    ((-0.1, [0, 0, 0], 1, 1, [0]), "resolution must be positive"),
    ((math.nan, [0, 0, 0], 1, 1, [0]), "resolution must be finite"),
    ((math.inf, [0, 0, 0], 1, 1, [0]), "resolution must be finite"),
    (("a", [0, 0, 0], 1, 1, [0]), "resolution must be a number"),
    ((0.1, [0, math.inf, 0], 1, 1, [0]), "origin y must be finite"),
    ((0.1, [0, 0, math.nan], 1, 1, [0]), "origin yaw must be finite"),
    ((0.1, [0, 0], 1, 1, [0]), "origin must be [x, y, yaw]"),
    ((0.1, [0, 0, 0], 0, 1, []), "width must be a positive whole number"),
    ((0.1, [0, 0, 0], 2.0, 1, [0, 0]), "width must be a positive whole number"),
    ((0.1, [0, 0, 0], 1, 2, [0, 101]), "data[1] = 101 is outside -1..100"),
    ((0.1, [0, 0, 0], 1, 2, [-2, 0]), "data[0] = -2 is outside -1..100"),
    ((0.1, [0, 0, 0], 1, 2, [0.5, 0]), "whole numbers -1..100"),
    ((0.1, [0, 0, 0], 1, 2, ["x", 0]), "whole numbers -1..100"),
    ((10.0, [0, 0, 0], 2000, 1, [0] * 2000), "beyond"),
])
def test_bad_fields_are_refused_naming_what_is_wrong(fields, message):
    with pytest.raises(SceneError, match=message.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        occupancy_grid(*fields)


def test_the_thresholds_classify_at_or_above_occupied_at_or_below_free_the_rest_unknown():
    values = [-1, 0, 25, 26, 64, 65, 100]
    cells = classify(occupancy_grid(1.0, [0, 0, 0], len(values), 1, values))
    assert cells.occupied[0].tolist() == [False, False, False, False, False, True, True]
    assert cells.unknown[0].tolist() == [True, False, False, True, True, False, False]
    assert cells.counts() == {"occupied": 2, "unknown": 3, "free": 2}
    tight = classify(occupancy_grid(1.0, [0, 0, 0], len(values), 1, values), occupied_threshold=26, free_threshold=25)
    assert tight.occupied[0].tolist() == [False, False, False, True, True, True, True]
    assert tight.unknown[0].tolist() == [True, False, False, False, False, False, False]


@pytest.mark.parametrize("occupied, free", [(25, 25), (50, 60), (101, 25), (65, -1), (65.0, 25), (True, 25)])
def test_thresholds_that_do_not_split_the_values_are_refused(occupied, free):
    with pytest.raises(SceneError, match="threshold"):
        thresholds(occupied, free)


def test_the_model_of_the_unknown_space_is_one_of_three():
    assert [unknown_space(name) for name in ("two_sided", "obstacle", "free")] == list(UnknownSpace)
    with pytest.raises(SceneError, match="two_sided, obstacle, free"):
        unknown_space("lethal")


def test_the_origins_yaw_turns_the_grid_about_the_origin():
    grid = occupancy_grid(0.25, [1.0, 2.0, math.pi / 2], 4, 4, [0] * 16)
    # one cell along the grid's x goes along the plane's y
    assert np.allclose(grid.to_plane([[1.0, 0.0], [0.0, 1.0]]), [[1.0, 2.25], [0.75, 2.0]])
    points = np.random.default_rng(1).uniform(-5, 5, (50, 2))
    assert np.allclose(grid.to_plane(grid.to_grid(points)), points)
