"""Generated occupancy maps of the three two-sided classes (oracles/occupancy_maps.py) against the
oracle over the cell squares themselves (oracles/occupancy_oracle.py, no code of the planner's):
feasible avoiding every unknown cell, infeasible even with every unknown cell free, and
reachable only through unknown cells, which must answer ``unknown`` (depends_on_unknown_space),
never feasible nor infeasible. Each map's dense twin (every cell split into 10 x 10, speckle
beyond the reach) must give the same answer."""
import numpy as np
import pytest

from fibration_ros.core.occupancy_grid import classify, occupancy_grid
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scene import Scene
from fibration_ros.planner.unknown_space import UnknownSpacePlanner
from oracles.independent_checker import check_trajectory
from oracles.occupancy_maps import FAMILIES, dense_twin, generated_maps, squares_scene
from oracles.occupancy_oracle import cell_classes, two_sided_label

ORACLE_CELLS = 128   # per joint
BUDGET = 2.0
DENSE_FACTOR = 10


def _answer(arm, query, data, resolution, origin):
    grid = occupancy_grid(resolution, origin, data.shape[1], data.shape[0], data.reshape(-1))
    result = UnknownSpacePlanner(Scene(arm), classify(grid)).plan(query, time_budget=BUDGET)
    if result.status is Status.UNKNOWN:
        return f"unknown:{result.unknown_reason.value}", result
    return result.status.value, result


@pytest.mark.parametrize("family", list(FAMILIES))
def test_generated_maps_and_their_dense_twins_are_answered_as_the_oracle_labels_them(family):
    (seed, (arm, query, data, resolution, origin)), = generated_maps(family, 1)
    label = two_sided_label(arm, query, data, resolution, origin, ORACLE_CELLS)
    assert label == FAMILIES[family], f"{family} seed {seed}: the oracle says {label}"
    answer, result = _answer(arm, query, data, resolution, origin)
    expected = "unknown:depends_on_unknown_space" if label == "unknown" else label
    assert answer == expected, f"{family} seed {seed}: {result.message}"
    occupied, unknown = cell_classes(data)
    if label == "feasible":
        referee = squares_scene(arm, occupied | unknown, resolution, origin)
        assert check_trajectory(referee, query, result.trajectory.positions), "the trajectory meets a cell"
    if label == "unknown":
        motion = np.asarray(result.stats["unknown_space"]["motion"]["positions"])
        assert check_trajectory(squares_scene(arm, occupied, resolution, origin), query, motion)
        assert result.unknown_reason is Reason.DEPENDS_ON_UNKNOWN_SPACE
    fine, step = dense_twin(data, resolution, DENSE_FACTOR, arm.total_length + arm.link_radius, origin, seed)
    dense_answer, dense = _answer(arm, query, fine, step, origin)
    assert dense_answer == answer, f"{family} seed {seed} dense twin: {dense.message}"
