"""A grid's cells as polygon obstacles: merged exactly, the outer side holding every cell square
and the inner side lying inside them, cells beyond the reach dropped, the unseen plane beyond
the grid counted as unknown, the same polygons however finely the cells split; and the cells a
motion sweeps."""
import math

import numpy as np
import pytest
import shapely

from fibration_ros.core.grid_obstacles import (ROUNDING_MARGIN, Side, cell_rectangles, cell_union,
                                               region_obstacles, within_reach)
from fibration_ros.core.grid_sweep import cells_report, swept_cells
from fibration_ros.core.grid_tiles import GridObstacles
from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.occupancy_grid import UnknownSpace, classify, occupancy_grid
from fibration_ros.core.scene import Arm
from oracles.occupancy_maps import cell_squares, dense_twin, generated_map


def test_row_runs_tile_the_cells_exactly():
    rng = np.random.default_rng(3)
    for _ in range(20):
        mask = rng.random((int(rng.integers(1, 30)), int(rng.integers(1, 30)))) < rng.uniform(0.1, 0.9)
        painted = np.zeros(mask.shape, dtype=int)
        for c0, r0, c1, r1 in cell_rectangles(mask):
            painted[r0:r1, c0:c1] += 1
        assert (painted == mask).all()
        union = cell_union(mask)
        assert union.area == mask.sum()


def test_outer_holds_every_cell_square_and_inner_lies_inside_them():
    rng = np.random.default_rng(7)
    data = np.where(rng.random((24, 30)) < 0.3, 100, 0).astype(np.int8)
    origin = (-1.7, 0.4, 0.7)
    grid = occupancy_grid(0.07, origin, 30, 24, data.reshape(-1))
    obstacles = GridObstacles(classify(grid), 100.0)   # reach everything
    squares = cell_squares(data == 100, 0.07, origin)
    outer = shapely.union_all([o.geometry() for o in obstacles.obstacles(UnknownSpace.FREE, Side.OUTER)])
    inner = shapely.union_all([o.geometry() for o in obstacles.obstacles(UnknownSpace.FREE, Side.INNER)])
    assert shapely.contains(outer, squares).all()
    exact = shapely.union_all(squares)
    assert shapely.contains(exact.buffer(1e-12), inner)
    assert exact.difference(inner.buffer(2 * ROUNDING_MARGIN)).area < 1e-15     # tight: only the margin
    assert outer.difference(exact.buffer(2 * ROUNDING_MARGIN)).area < 1e-15


def test_cells_beyond_the_reach_are_dropped_and_only_those():
    grid = occupancy_grid(0.3, [-4.0, -2.5, 0.4], 25, 20, [100] * 500)
    kept = within_reach(grid, 2.0)
    rows, columns = np.indices(kept.shape)
    distance = shapely.distance(shapely.Point(0, 0), cell_squares(np.ones(kept.shape), 0.3, (-4.0, -2.5, 0.4)))
    assert (kept.reshape(-1) == (distance <= 2.0 + 1e-9)).all()
    assert 0 < kept.sum() < kept.size


def test_the_reach_window_holds_every_cell_within_the_reach():
    """Only the window about the base is measured: every cell outside it lies farther (a map far
    larger than the reach costs its window), whatever the yaw and wherever the base lies."""
    rng = np.random.default_rng(11)
    for _ in range(40):
        width, height = (int(v) for v in rng.integers(1, 60, 2))
        resolution = float(rng.choice([0.05, 0.1, 0.37]))
        origin = (float(rng.uniform(-4, 2)), float(rng.uniform(-4, 2)), float(rng.uniform(-4, 4)))
        grid = occupancy_grid(resolution, origin, width, height, [0] * (width * height))
        radius = float(rng.uniform(0.05, 3.0))
        distance = shapely.distance(shapely.Point(0, 0), cell_squares(np.ones((height, width)), resolution, origin))
        assert (within_reach(grid, radius).reshape(-1) == (distance <= radius + 1e-9)).all()


def test_the_unseen_plane_beyond_a_small_grid_is_unknown_space():
    # a 1.2 m grid about the base, all free, for a 2.4 m arm
    grid = occupancy_grid(0.1, [-0.6, -0.6, 0.0], 12, 12, [0] * 144)
    obstacles = GridObstacles(classify(grid), 2.4)
    unknown = shapely.union_all([o.geometry() for o in obstacles.obstacles(UnknownSpace.OBSTACLE, Side.INNER)])
    assert unknown.contains(shapely.Point(1.0, 0.0)) and unknown.contains(shapely.Point(-1.6, 1.6))
    assert not unknown.intersects(shapely.box(-0.59, -0.59, 0.59, 0.59))
    assert not obstacles.obstacles(UnknownSpace.FREE, Side.OUTER)
    # the outer side holds everything within the reach that lies off the grid
    outer = shapely.union_all([o.geometry() for o in obstacles.obstacles(UnknownSpace.OBSTACLE, Side.OUTER)])
    reach = shapely.Point(0, 0).buffer(2.4, quad_segs=64)
    assert reach.difference(shapely.box(-0.6, -0.6, 0.6, 0.6)).difference(outer).area == 0.0


def test_far_speckle_makes_no_obstacle():
    data = np.zeros((60, 60), dtype=np.int8)
    data[0, :] = 100
    data[-1, ::3] = -1
    grid = occupancy_grid(0.1, [-3.0, -3.0, 0.0], 60, 60, data.reshape(-1))
    obstacles = GridObstacles(classify(grid), 2.44)
    assert obstacles.occupied.sum() == 0 and obstacles.unknown.sum() == 0
    assert not obstacles.obstacles(UnknownSpace.OBSTACLE, Side.OUTER)


@pytest.mark.parametrize("seed, family", [(4, "clear"), (1, "gated")])
def test_a_dense_twin_gives_the_same_obstacles(seed, family):
    arm, _, data, resolution, origin = generated_map(family, seed)
    reach = arm.total_length + arm.link_radius
    fine, step = dense_twin(data, resolution, 10, reach, origin, seed)
    coarse_grid = occupancy_grid(resolution, origin, data.shape[1], data.shape[0], data.reshape(-1))
    fine_grid = occupancy_grid(step, origin, fine.shape[1], fine.shape[0], fine.reshape(-1))
    assert (fine != np.repeat(np.repeat(data, 10, 0), 10, 1)).any()   # the speckle is there
    coarse, dense = GridObstacles(classify(coarse_grid), reach), GridObstacles(classify(fine_grid), reach)
    for model in (UnknownSpace.FREE, UnknownSpace.OBSTACLE):
        for side in Side:   # piece by piece: the same tiles, the same polygons
            pieces = list(zip(coarse.obstacles(model, side), dense.obstacles(model, side), strict=True))
            assert pieces
            for a, b in pieces:
                assert a.name == b.name
                assert shapely.get_num_coordinates(a.geometry()) == shapely.get_num_coordinates(b.geometry())
                assert a.geometry().symmetric_difference(b.geometry()).area < 1e-12


def _cells_met(arm, every, samples):
    """The cells the thick links at ``samples`` meet (shapely, 64-gon caps)."""
    joints = joint_positions(arm.link_lengths, samples)
    links = shapely.buffer(shapely.linestrings(np.stack([joints[:, :-1], joints[:, 1:]], axis=2).reshape(-1, 2, 2)),
                           arm.link_radius, quad_segs=16)
    touched = shapely.STRtree(cell_squares(every, 0.05, (-3.0, -3.0, 0.0))).query(links, predicate="intersects")
    truth = np.zeros(every.size, dtype=bool)
    truth[np.unique(touched[1])] = True
    return truth.reshape(every.shape)


def test_the_swept_cells_hold_every_cell_the_motion_meets():
    arm = Arm((1.0, 0.8, 0.6), link_radius=0.02)
    grid = occupancy_grid(0.05, [-3.0, -3.0, 0.0], 120, 120, [-1] * 14400)
    every = np.ones((120, 120), dtype=bool)
    path = np.array([[0.0, 0.5, -0.5], [0.6, 0.2, 0.4], [1.4, -0.3, 0.9]])
    met, leaves = swept_cells(grid, every, arm, path)
    assert not leaves
    t = np.linspace(0, 1, 300)[:, None]   # 300 configurations along each motion
    first = _cells_met(arm, every, path[0] + t * (path[1] - path[0]))
    truth = first | _cells_met(arm, every, path[1] + t * (path[2] - path[1]))
    assert met[truth].all()
    assert met.sum() <= 1.5 * truth.sum()   # an outer bound, not a loose one
    report = cells_report(grid, met)
    assert report["cells"] == met.sum() and sum((c1 - c0) * (r1 - r0) for c0, r0, c1, r1 in report["rectangles"]) \
        == met.sum()
    # the motions certified clear are left out
    only_first, _ = swept_cells(grid, every, arm, path, steps=[True, False])
    assert only_first[first].all() and only_first.sum() < met.sum()
    assert not swept_cells(grid, every, arm, path, steps=[False, False])[0].any()


def test_a_sliver_is_held_by_a_square_outside_and_dropped_inside():
    grid = occupancy_grid(0.1, [0.0, 0.0, 0.0], 4, 4, [0] * 16)
    sliver = shapely.Polygon([(2.0, 2.0), (2.00001, 2.0), (2.0, 2.00001)])   # cell units: 5e-13 m^2
    region = shapely.union(shapely.box(0.0, 0.0, 1.0, 1.0), sliver)
    outer = region_obstacles(grid, region, Side.OUTER, "cells")
    inner = region_obstacles(grid, region, Side.INNER, "cells")
    assert len(outer) == 2 and len(inner) == 1
    placed = shapely.Polygon([(0.2, 0.2), (0.200001, 0.2), (0.2, 0.200001)])
    assert any(shapely.contains(o.geometry(), placed) for o in outer)
