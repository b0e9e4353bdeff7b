"""A grid's obstacles tile by tile (core/grid_tiles): the tiles' pieces together are the exact
region, grown on the outer side and shrunk on the inner side with no crack where a region runs
across a tile's edge; an update of some cells rebuilds only the tiles they touch and gives what
a fresh build gives; and the tiles a cell touches."""
import numpy as np
import pytest
import shapely

from fibration_ros.core.grid_obstacles import ROUNDING_MARGIN, Side
from fibration_ros.core.grid_tiles import GridObstacles, TileGrid
from fibration_ros.core.occupancy_grid import UnknownSpace, classify, occupancy_grid
from oracles.occupancy_maps import cell_squares

MODELS = (UnknownSpace.FREE, UnknownSpace.OBSTACLE)


def _union(obstacles):
    return shapely.union_all([o.geometry() for o in obstacles])


@pytest.mark.parametrize("yaw", [0.0, 0.7])
def test_the_tiles_pieces_are_the_region_grown_and_shrunk_without_cracks(yaw):
    # walls of cells across many tiles (0.5 m tiles of 5 cm cells), a rotated grid within an
    # arm's reach of 4 m, a block of unknown cells
    data = np.zeros((56, 60), dtype=np.int8)
    data[30, 3:57] = 100
    data[5:50, 20] = 100
    data[10:14, 40:55] = -1
    origin = (-1.5, -1.4, yaw)
    grid = occupancy_grid(0.05, origin, 60, 56, data.reshape(-1))
    obstacles = GridObstacles(classify(grid), 4.0)
    assert obstacles.tiles.size_m == 0.5 and obstacles.occupied.sum() == (data == 100).sum()
    exact = shapely.union_all(cell_squares(data == 100, 0.05, origin))
    outer = _union(obstacles.obstacles(UnknownSpace.FREE, Side.OUTER))
    inner = _union(obstacles.obstacles(UnknownSpace.FREE, Side.INNER))
    assert shapely.contains(outer, cell_squares(data == 100, 0.05, origin)).all()
    assert outer.difference(exact.buffer(2 * ROUNDING_MARGIN, join_style="mitre")).area < 1e-15
    assert shapely.contains(exact.buffer(1e-12), inner)
    # no crack: everything of the cells 4 margins inside them is inside some inner piece (a crack
    # between two tiles' pieces along a 3 m wall would leave 3 m x 2e-9 m = 6e-9 m^2)
    deep = exact.buffer(-4 * ROUNDING_MARGIN, join_style="mitre")
    assert deep.difference(inner).area < 1e-15
    tiles = obstacles.obstacles(UnknownSpace.FREE, Side.INNER)
    assert len({o.name.split(", ")[1] for o in tiles}) >= 8   # the walls' pieces come from many tiles


def _grid(data, origin=(-3.0, -3.0, 0.0), resolution=0.05):
    return occupancy_grid(resolution, origin, data.shape[1], data.shape[0], data.reshape(-1))


def test_an_update_rebuilds_only_the_tiles_its_cells_touch_and_equals_a_fresh_build():
    rng = np.random.default_rng(5)
    data = np.where(rng.random((120, 120)) < 0.02, 100, 0).astype(np.int8)
    data[70:100, 10:50] = -1
    before = GridObstacles(classify(_grid(data)), 2.4)
    for model in MODELS:
        for side in Side:
            before.obstacles(model, side)
    changed = data.copy()
    changed[40:52, 60:72] = 100   # a 0.6 m object, 1 % of the cells
    changed[80, 20] = 0
    after = before.updated(classify(_grid(changed)))
    fresh = GridObstacles(classify(_grid(changed)), 2.4)
    for model in MODELS:
        for side in Side:
            assert after.obstacles(model, side) == fresh.obstacles(model, side)
    touched = after.tiles.touched(changed != data)
    built = after.summary()["tiles"]
    assert 0 < built["free_model_built"] <= len(touched) < len(after.tiles) / 4
    assert built["obstacle_model_built"] <= len(touched)
    # the untouched tiles' polygons are the very ones of the build before
    kept = set(before.obstacles(UnknownSpace.OBSTACLE, Side.INNER)) & set(after.obstacles(UnknownSpace.OBSTACLE,
                                                                                        Side.INNER))
    assert len(kept) > len(after.obstacles(UnknownSpace.OBSTACLE, Side.INNER)) / 2


def test_another_grid_geometry_builds_every_tile_again():
    data = np.zeros((60, 60), dtype=np.int8)
    data[10:20, 10:20] = 100
    before = GridObstacles(classify(_grid(data)), 2.4)
    before.obstacles(UnknownSpace.FREE, Side.OUTER)
    moved = before.updated(classify(_grid(data, origin=(-3.0, -2.9, 0.0))))
    assert moved.tiles is not before.tiles
    assert moved.obstacles(UnknownSpace.FREE, Side.OUTER) == \
        GridObstacles(classify(_grid(data, origin=(-3.0, -2.9, 0.0))), 2.4).obstacles(UnknownSpace.FREE, Side.OUTER)


def test_a_cell_on_a_tiles_edge_touches_both_tiles():
    grid = _grid(np.zeros((60, 60), dtype=np.int8), resolution=0.1)   # 0.5 m tiles: 5 cells
    tiles = TileGrid(grid, 2.5)
    assert np.all(np.diff(tiles.edges[0]) == 5)
    edge = int(tiles.edges[0][3])
    mask = np.zeros((60, 60), dtype=bool)
    row = int(tiles.edges[1][2]) + 2   # inside a tile along y
    mask[row, edge] = True             # the first cell of tile 3 along x
    touched = tiles.keys[tiles.touched(mask)]
    assert sorted(map(tuple, touched)) == [(2, 2), (3, 2)]
    mask[:] = False
    mask[row, edge + 2] = True         # inside tile 3
    assert [tuple(k) for k in tiles.keys[tiles.touched(mask)]] == [(3, 2)]


@pytest.mark.parametrize("resolution, origin", [
    (3.1067484010853246, (-4.498436897586426, -1.2648769148667025, 0.27410390540137985)),   # one cell, base on its edge
    (0.3, (-2.0, -2.0, 0.0)), (0.07, (-1.53, -1.49, 0.4)), (2.0, (-0.5, -0.7, 1.0))])
def test_the_tiles_hold_the_square_about_the_base_however_large_the_cells(resolution, origin):
    """Edges rounded to cell edges still hold the reach's square: a cell larger than a tile, or
    the last multiple of the tile's side rounded inwards, left part of the reach in no tile (and
    a one-cell map's unseen plane beyond it out of the obstacles)."""
    width = max(1, int(4.0 / resolution))
    grid = occupancy_grid(resolution, origin, width, width, np.zeros(width * width, dtype=np.int8))
    radius = 1.2
    tiles = TileGrid(grid, radius)
    base, extent = grid.to_grid(np.zeros(2)), radius / resolution
    assert len(tiles) > 0
    assert (tiles.boxes[:, :2].min(axis=0) <= base - extent).all()
    assert (tiles.boxes[:, 2:].max(axis=0) >= base + extent).all()
    beyond = GridObstacles(classify(grid), radius).obstacles(UnknownSpace.OBSTACLE, Side.OUTER)
    reach_disk = shapely.Point(0.0, 0.0).buffer(radius, quad_segs=64)
    outside = reach_disk.difference(shapely.Polygon(grid.to_plane([(0, 0), (width, 0), (width, width), (0, width)])))
    assert outside.difference(_union(beyond)).area < 1e-12 if beyond else outside.area < 1e-12
