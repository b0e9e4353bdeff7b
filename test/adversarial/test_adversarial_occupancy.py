"""Adversarial occupancy grids at a modest size: no wrong answer, ``unknown`` allowed.

The cases come from adversarial/occupancy_cases.py (the full sweep is
test/adversarial/attack_occupancy.py) and are judged there by a referee that shares no code with
the planner's grid geometry: the cell squares themselves and the plane beyond the grid, checked
by the independent checker; the unknown cells a ``depends_on_unknown_space`` motion meets,
found by sampling it; witness motions the grids were built around; the torus oracle over the
squares for 2R. Beside them: the reproducers in adversarial/occupancy/ (inputs that raised out
of the loader or the planner), the map reader against map_io.cpp's arithmetic written out per
pixel, the cells' polygons against the squares, and a grid update.
"""
import math
from pathlib import Path

import numpy as np
import pytest

from adversarial import occupancy_cases as cases
from fibration_ros.core.grid_obstacles import Side
from fibration_ros.core.grid_tiles import GridObstacles
from fibration_ros.core.map_server_map import cell_values, load_map
from fibration_ros.core.occupancy_grid import UnknownSpace
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, SceneError
from fibration_ros.planner.unknown_space import UnknownSpacePlanner

REPRODUCERS = Path(__file__).resolve().parent / "occupancy"
BUDGET = 0.5
# (family, seed): one case each, chosen among the first seeds for what they exercise
GENERATED = [("speckle", 2), ("edge", 5), ("thick", 1), ("through", 0), ("start_unknown", 0),
             ("goal_unknown", 0), ("slot", 2), ("slot", 4), ("hair", 1), ("maze", 1), ("random", 3),
             ("degenerate", 0), ("degenerate", 2), ("degenerate", 3)]


def _case(family, seed):
    case = cases.FAMILIES[family](seed)
    assert case is not None, f"{family} seed {seed} draws no case"
    return case


# ---- inputs that raised -----------------------------------------------------------------------
@pytest.mark.parametrize("name, message", [
    ("huge_image", "more pixels than the 67108864"),
    ("large_image", "9000 x 8000 pixels, more than the 67108864"),
    ("not_utf8", "is not UTF-8 text"),
    ("tiny_resolution", "resolution must be at least"),
])
def test_bad_maps_are_refused_with_a_clear_error(name, message):
    """Each raised something other than SceneError (out of the loader, or out of plan())."""
    with pytest.raises(SceneError, match=message):
        scenario = load_scenario(REPRODUCERS / f"{name}.yaml")
        occupancy = scenario.occupancy
        UnknownSpacePlanner(scenario.scene, occupancy.cells(), occupancy.unknown_space).plan(scenario.query, 0.2)


def test_a_grid_of_too_many_cells_is_refused_before_its_data_is_read():
    from fibration_ros.core.occupancy_grid import occupancy_grid

    with pytest.raises(SceneError, match="9000 x 8000 cells, more than"):
        occupancy_grid(0.001, (0.0, 0.0, 0.0), 9000, 8000, [])


# ---- generated cases against the referee ------------------------------------------------------
@pytest.mark.parametrize("family, seed", GENERATED)
def test_generated_grids_are_answered_right(family, seed):
    case = _case(family, seed)
    labels = cases.torus_labels(case, 128) if case.arm.n == 2 else {}
    result = cases.plan(case, budget=BUDGET)
    assert cases.judge(case, result, oracle=labels) == [], cases.scenario_yaml(case)


@pytest.mark.parametrize("model", ["obstacle", "free"])
@pytest.mark.parametrize("family, seed", [("through", 0), ("start_unknown", 0)])
def test_the_one_sided_models_answer_for_their_model(family, seed, model):
    case = _case(family, seed)
    result = cases.plan(case, model, budget=BUDGET)
    assert cases.judge(case, result, model) == [], cases.scenario_yaml(case, model)
    if result.status.value != "unknown":
        assert result.stats["unknown_space"]["holds_for"] in ("any", model)


@pytest.mark.parametrize("family, seed, factor", [("through", 0, 3), ("edge", 5, 2)])
def test_a_dense_twin_answers_as_its_map(family, seed, factor):
    case = _case(family, seed)
    coarse = cases.answer_of(cases.plan(case, budget=BUDGET))
    twin = cases.dense_twin(case, factor, seed)
    result = cases.plan(twin, budget=BUDGET)
    assert cases.answer_of(result) == coarse
    assert cases.judge(twin, result) == []


def test_a_grid_update_is_answered_as_a_fresh_planner_would():
    case = _case("through", 0)
    planner = UnknownSpacePlanner(Scene(case.arm), cases.grid_cells(case))
    planner.plan(case.query, time_budget=BUDGET)
    for step in range(2):
        case = cases.updated_case(case, step)
        planner.update(cells=cases.grid_cells(case))
        result = planner.plan(case.query, time_budget=BUDGET)
        assert cases.judge(case, result) == [], cases.scenario_yaml(case)


# ---- the map reader and the cells' polygons ------------------------------------------------------
def _map_io(grey, mode, negate, occupied_thresh, free_thresh):
    """map_io.cpp's loadMapFromFile per pixel, as its Eigen expressions compute it (float32,
    the thresholds cast to float32 for the comparisons)."""
    out = np.empty(grey.shape, dtype=np.int8)
    occupied_t, free_t = np.float32(occupied_thresh), np.float32(free_thresh)
    for index, g in np.ndenumerate(grey):
        if mode == "raw":
            value = int(np.array(g, dtype=np.uint8).view(np.int8))
            out[index] = value if 0 <= value <= 100 else -1
            continue
        p = np.float32(g) / np.float32(255.0)
        p = p if negate else np.float32(1.0) - p
        value = -1
        if p >= occupied_t:
            value = 100
        if p <= free_t:
            value = 0
        if mode == "scale" and free_t < p < occupied_t:
            scaled = (p - free_t) / np.float32(occupied_thresh - free_thresh) * np.float32(100.0)
            value = int(math.floor(float(scaled) + 0.5))   # std::round of a positive float
        out[index] = value
    return out


def test_map_values_match_map_io_for_every_grey():
    grey = np.arange(256, dtype=np.uint8)
    rng = np.random.default_rng(5)
    thresholds = [(0.65, 0.196), (0.65, 0.25), (0.6, 0.4), (166 / 255, 50 / 255), (1.0, 0.0)]
    thresholds += [tuple(sorted(rng.uniform(0, 1, 2))[::-1]) for _ in range(6)]
    for occupied, free in thresholds:
        for mode in ("trinary", "scale", "raw"):
            for negate in (False, True):
                assert np.array_equal(cell_values(grey, None, mode, negate, occupied, free),
                                      _map_io(grey, mode, negate, occupied, free)), (mode, negate, occupied, free)


def test_the_image_lower_left_pixel_lies_at_the_origin(tmp_path):
    rng = np.random.default_rng(2)
    image = rng.choice(np.array([0, 205, 254], dtype=np.uint8), (5, 7))
    (tmp_path / "m.pgm").write_bytes(b"P5\n7 5\n255\n" + image.tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.3]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    grid = load_map(tmp_path / "m.yaml").grid
    assert (grid.origin_x, grid.origin_y, grid.origin_yaw) == (1.0, -2.0, 0.3)
    assert np.array_equal(grid.data, _map_io(image, "trinary", False, 0.65, 0.196)[::-1])


@pytest.mark.parametrize("seed", range(3))
def test_the_outer_polygons_hold_the_squares_and_the_inner_lie_inside(seed):
    case = _case("speckle", seed)
    obstacles = GridObstacles(cases.grid_cells(case), case.reach)
    occupied, unknown = case.classes()
    assert cases.polygon_misses(case, occupied, obstacles.obstacles(UnknownSpace.FREE, Side.OUTER),
                                obstacles.obstacles(UnknownSpace.FREE, Side.INNER), case.reach) == []
    assert cases.polygon_misses(case, occupied | unknown, obstacles.obstacles(UnknownSpace.OBSTACLE, Side.OUTER),
                                (), case.reach) == []


def test_the_referee_catches_a_trajectory_through_an_unknown_cell():
    """The referee itself: a depends_on_unknown_space motion is no two-sided feasible."""
    case = _case("through", 0)
    planner = UnknownSpacePlanner(Scene(case.arm), cases.grid_cells(case), UnknownSpace.FREE, Resolution())
    result = planner.plan(case.query, time_budget=BUDGET)
    assert result.status.value == "feasible" and result.stats["unknown_space"]["holds_for"] == "free"
    result.stats["unknown_space"]["holds_for"] = "any"   # as if it were claimed safe whatever the unseen space
    assert any("fails the referee" in line for line in cases.judge(case, result, "free"))
    result.stats["unknown_space"]["holds_for"] = "free"
    result.stats["unknown_space"]["crossed"]["rectangles"] = []
    assert any("crossed misses" in line for line in cases.judge(case, result, "free"))
