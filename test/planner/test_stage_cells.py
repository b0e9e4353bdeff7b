"""The stage pictures' cells (planner/stage_cells): the merged rectangles cover each cell of a
lattice mask exactly once."""
from __future__ import annotations

import numpy as np
import pytest

from oracles.rectangles import covered

from fibration_ros.planner.stage_cells import merged_rectangles


@pytest.mark.parametrize("fill", [0.0, 0.3, 0.7, 1.0])
def test_merged_rectangles_cover_each_cell_of_the_mask_once(fill):
    rng = np.random.default_rng(int(fill * 10))
    mask = rng.random((37, 53)) < fill
    mask[5:20, 10:40] = fill > 0.5   # a block, as a stage's interior
    rectangles = merged_rectangles(mask)
    assert np.array_equal(covered(rectangles, mask.shape), mask.astype(int))
    assert len(rectangles) <= mask.sum()
