"""An occupancy grid's cells as the polygon obstacles the planner understands.

Cells are exact squares. A set of cells is merged exactly: each row's runs of cells become
rectangles, runs spanning the same columns in consecutive rows one taller rectangle, and their
union is taken in cell units, where every vertex is a whole number (so the union and the
dropping of collinear vertices are exact). Only then is it placed in the plane, and each use
gets the side it needs (``Side``):
- ``OUTER`` contains the cells (grown by ``ROUNDING_MARGIN``): what a trajectory is verified
  against, so a motion clear of it is clear of every cell;
- ``INNER`` lies inside them (shrunk by as much): what a proof uses, so whatever it proves
  unreachable is unreachable among the cells themselves.
The margin covers the rounding of placing whole-number vertices in the plane (the origin's yaw
and the resolution), about 1e-12 m for coordinates of 1e4 m.

Cells beyond the arm's reach (plus its link radius and a margin) are dropped first: no link
can meet them, so dropping them is exact, and far speckle costs nothing. The plane outside the
grid is unseen: within the reach it is unknown space like the unknown cells (``beyond_grid``).
"""
from __future__ import annotations

import math
from enum import Enum

import numpy as np
import shapely
from shapely.geometry import Polygon

from fibration_ros.core.occupancy_grid import OccupancyGrid
from fibration_ros.core.scene import PolygonObstacle, SceneError

# (m) how far OUTER grows and INNER shrinks the exact cells: far above the rounding of placing
# a vertex (about 2e-16 times its coordinates, at most 1e4 m), far below any clearance that matters
ROUNDING_MARGIN = 1e-9
# (m) added to the arm's reach and link radius before cells are dropped as out of reach
REACH_MARGIN = 1e-6
# vertices of the polygon circumscribing the reach disk (the unseen plane beyond the grid)
REACH_POLYGON_VERTICES = 64
# (m) pieces of a region smaller than this square are slivers of a cut, not obstacles of their own
SMALLEST_PIECE = 1e-5


class Side(str, Enum):
    """Which side an approximation errs on: ``outer`` contains the cells, ``inner`` lies inside."""

    OUTER = "outer"
    INNER = "inner"


def cell_rectangles(mask: np.ndarray) -> np.ndarray:
    """(K, 4) rectangles [column0, row0, column1, row1] (cell units, whole numbers) that tile
    the True cells of a (height, width) mask exactly: each row's runs, and a run repeated over
    consecutive rows merged into one."""
    mask = np.asarray(mask, dtype=bool)
    edges = np.diff(np.pad(mask, ((0, 0), (1, 1))).astype(np.int8), axis=1)
    rows, begins = np.nonzero(edges == 1)
    ends = np.nonzero(edges == -1)[1]   # row-major order: the i-th end closes the i-th begin
    if not len(rows):
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, ends, begins))   # equal runs together, rows ascending
    rows, begins, ends = rows[order], begins[order], ends[order]
    new = np.ones(len(rows), dtype=bool)
    new[1:] = (begins[1:] != begins[:-1]) | (ends[1:] != ends[:-1]) | (rows[1:] != rows[:-1] + 1)
    first = np.nonzero(new)[0]
    last = np.append(first[1:], len(rows)) - 1
    return np.stack([begins[first], rows[first], ends[first], rows[last] + 1], axis=1).astype(np.int64)


def cell_union(mask: np.ndarray, offset: tuple[int, int] = (0, 0)):
    """The union of the True cells (cell units), exact, with no collinear vertex left; ``mask``
    may be a window of a grid whose cell (0, 0) is the grid's (column, row) ``offset``."""
    rectangles = cell_rectangles(mask) + np.array([offset[0], offset[1], offset[0], offset[1]])
    if not len(rectangles):
        return Polygon()
    union = shapely.union_all(shapely.box(*rectangles.T.astype(float)))
    return shapely.simplify(union, 0.0)   # whole-number vertices: a collinear one is exactly collinear


def reach_window(grid: OccupancyGrid, radius: float) -> tuple[slice, slice]:
    """The rows and columns of the cells that may come within ``radius`` (m) of the base: the
    square about it in the grid's frame. Every other cell lies farther along one axis, so the
    work on a map far larger than the arm's reach is the window's, not the map's."""
    base = grid.to_grid(np.zeros(2))
    limit = radius / grid.resolution * (1 + 1e-9) + 1e-9

    def span(centre: float, count: int) -> slice:
        return slice(int(np.clip(np.floor(centre - limit) - 1, 0, count)),
                     int(np.clip(np.ceil(centre + limit) + 1, 0, count)))
    return span(base[1], grid.height), span(base[0], grid.width)


def within_reach(grid: OccupancyGrid, radius: float) -> np.ndarray:
    """(height, width) mask of the cells whose closed square comes within ``radius`` (m) of the
    base (the origin of the plane): the others no link can meet. Errs on keeping a cell."""
    rows, columns = reach_window(grid, radius)
    bx, by = grid.to_grid(np.zeros(2))
    column, row = np.arange(columns.start, columns.stop, dtype=float), np.arange(rows.start, rows.stop, dtype=float)
    dx = np.maximum(np.maximum(column - bx, bx - column - 1.0), 0.0)
    dy = np.maximum(np.maximum(row - by, by - row - 1.0), 0.0)
    limit = radius / grid.resolution * (1 + 1e-9) + 1e-9
    near = np.zeros((grid.height, grid.width), dtype=bool)
    near[rows, columns] = dy[:, None] ** 2 + dx[None, :] ** 2 <= limit * limit
    return near


def reach_polygon(grid: OccupancyGrid, radius: float) -> Polygon:
    """A polygon circumscribing the disk of ``radius`` (m) about the base, in cell units: cutting
    a region to it changes nothing within the reach and leaves fewer vertices than the cells'
    staircase along the reach."""
    centre = grid.to_grid(np.zeros(2))
    circumradius = radius / grid.resolution / math.cos(math.pi / REACH_POLYGON_VERTICES) * (1 + 1e-9)
    angle = np.arange(REACH_POLYGON_VERTICES) * (2 * math.pi / REACH_POLYGON_VERTICES)
    return Polygon(centre + circumradius * np.stack([np.cos(angle), np.sin(angle)], axis=1))


def beyond_grid(grid: OccupancyGrid, reach: Polygon):
    """The unseen plane outside the grid within the ``reach`` polygon (cell units): it lies
    outside the grid (so in the unseen plane) and holds every point of it within the reach,
    right for either side."""
    return reach.difference(shapely.box(0.0, 0.0, float(grid.width), float(grid.height)))


def region_obstacles(grid: OccupancyGrid, region, side: Side, name: str) -> tuple[PolygonObstacle, ...]:
    """A region in cell units (``cell_union``, ``beyond_grid``) as polygon obstacles in the plane,
    on ``side``: grown (OUTER) or shrunk (INNER) by ROUNDING_MARGIN (``offset_region``), then
    placed (``placed_obstacles``). Each piece of the region is offset on its own (the pieces meet
    at most at corners, so the pieces grown hold the region grown and the pieces shrunk lie
    inside it): GEOS's buffer of the whole would union them again, seconds for the thousands of
    pieces of speckle."""
    if region.is_empty:
        return ()
    return placed_obstacles(grid, offset_region(grid, shapely.get_parts(region), side), side, name)


def offset_region(grid: OccupancyGrid, region, side: Side):
    """The region (cell units; a geometry or an array of them, each offset on its own) grown
    (OUTER) or shrunk (INNER) by ROUNDING_MARGIN, mitred so that a grown corner holds the round
    one and a shrunk notch stays inside the region."""
    margin = ROUNDING_MARGIN / grid.resolution * (1.0 if side is Side.OUTER else -1.0)
    return shapely.buffer(region, margin, join_style="mitre", mitre_limit=4.0)


def placed_obstacles(grid: OccupancyGrid, region, side: Side, name: str) -> tuple[PolygonObstacle, ...]:
    """An offset region (cell units) placed in the plane as polygon obstacles named ``name 1``,
    ``name 2``, ... (``placed_parts``)."""
    parts = shapely.get_parts(region)
    parts, _ = placed_parts(grid, parts, side, np.zeros(len(parts), dtype=np.int64))
    return obstacles_of(parts, [f"{name} {index + 1}" for index in range(len(parts))])


def placed_parts(grid: OccupancyGrid, parts: np.ndarray, side: Side, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polygons of an offset region (cell units) placed in the plane, each with its label. A
    piece too small to be an obstacle (a sliver the reach polygon cuts off a cell) is dropped
    from INNER, which only shrinks it, and replaced in OUTER by a square that holds it."""
    parts = shapely.transform(parts, grid.to_plane)
    keep = ~shapely.is_empty(parts)
    parts, labels = parts[keep], labels[keep]
    small = shapely.area(parts) <= SMALLEST_PIECE ** 2
    if small.any() and side is Side.OUTER:
        low, high = np.split(shapely.bounds(parts[small]), 2, axis=1)
        middle, half = (low + high) / 2, np.maximum((high - low).max(axis=1, keepdims=True) / 2, SMALLEST_PIECE)
        parts = np.concatenate([parts[~small], shapely.box(*(middle - half).T, *(middle + half).T)])
        labels = np.concatenate([labels[~small], labels[small]])
    elif small.any():
        parts, labels = parts[~small], labels[~small]
    if not shapely.is_valid(parts).all():   # GEOS's buffer promises valid polygons: never trust silently
        raise SceneError("the merged cells gave an invalid polygon")
    return parts, labels


def obstacles_of(parts, names) -> tuple[PolygonObstacle, ...]:
    """Placed polygons as PolygonObstacles: valid by construction and checked in one call
    (``placed_parts``), not by polygon_obstacle's checks piece by piece."""
    return tuple(PolygonObstacle(_ring(polygon.exterior), tuple(_ring(ring) for ring in polygon.interiors), name)
                 for polygon, name in zip(parts, names))


def _ring(ring) -> tuple[tuple[float, float], ...]:
    return tuple(map(tuple, np.asarray(ring.coords)[:-1].tolist()))
