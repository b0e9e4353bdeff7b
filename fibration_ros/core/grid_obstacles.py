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

from fibration_ros.core.occupancy_grid import GridCells, OccupancyGrid, UnknownSpace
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
    on ``side``: grown (OUTER) or shrunk (INNER) by ROUNDING_MARGIN, mitred so that a grown corner
    holds the round one and a shrunk notch stays inside the region. A piece too small to be an
    obstacle (a sliver the reach polygon cuts off a cell) is dropped from INNER, which only
    shrinks it, and replaced in OUTER by a square that holds it. Each piece of the region is
    offset on its own (the pieces meet at most at corners, so the pieces grown hold the region
    grown and the pieces shrunk lie inside it): GEOS's buffer of the whole would union them
    again, seconds for the thousands of pieces of speckle."""
    if region.is_empty:
        return ()
    margin = ROUNDING_MARGIN / grid.resolution * (1.0 if side is Side.OUTER else -1.0)
    offset = shapely.buffer(shapely.get_parts(region), margin, join_style="mitre", mitre_limit=4.0)
    parts = shapely.get_parts(shapely.transform(offset, grid.to_plane))
    parts = parts[~shapely.is_empty(parts)]
    small = shapely.area(parts) <= SMALLEST_PIECE ** 2
    if small.any() and side is Side.OUTER:
        low, high = np.split(shapely.bounds(parts[small]), 2, axis=1)
        middle, half = (low + high) / 2, np.maximum((high - low).max(axis=1, keepdims=True) / 2, SMALLEST_PIECE)
        parts = np.concatenate([parts[~small], shapely.box(*(middle - half).T, *(middle + half).T)])
    elif small.any():
        parts = parts[~small]
    if not shapely.is_valid(parts).all():   # GEOS's buffer promises valid polygons: never trust silently
        raise SceneError(f"{name}: the merged cells gave an invalid polygon")
    # valid by construction and checked above, in one call: not polygon_obstacle's checks per piece
    return tuple(PolygonObstacle(_ring(polygon.exterior), tuple(_ring(ring) for ring in polygon.interiors),
                                 f"{name} {index + 1}") for index, polygon in enumerate(parts))


def _ring(ring) -> tuple[tuple[float, float], ...]:
    return tuple(map(tuple, np.asarray(ring.coords)[:-1].tolist()))


class GridObstacles:
    """A classified grid's obstacles for an arm that reaches ``reach`` m from the base (its
    length plus its link radius): the cells within that reach, merged, per model of the
    unknown space and side, built once when first asked.

    ``obstacles(UnknownSpace.FREE, side)``: the occupied cells; ``obstacles(UnknownSpace.OBSTACLE,
    side)``: the occupied and the unknown cells and the unseen plane beyond the grid, in one union.
    """

    def __init__(self, cells: GridCells, reach: float):
        self.cells = cells
        self.grid = cells.grid
        self.reach = reach + REACH_MARGIN
        self._reach_polygon = reach_polygon(self.grid, self.reach)
        # every cell meeting the reach polygon, so that cutting to it leaves the same region
        # however finely the cells split
        radius = self.reach / math.cos(math.pi / REACH_POLYGON_VERTICES) * (1 + 1e-6)
        self._window = reach_window(self.grid, radius)   # every cell outside it lies beyond the reach
        near = within_reach(self.grid, radius)
        self.occupied = cells.occupied & near
        self.unknown = cells.unknown & near
        self._regions: dict[UnknownSpace, object] = {}
        self._obstacles: dict[tuple[UnknownSpace, Side], tuple[PolygonObstacle, ...]] = {}

    def region(self, model: UnknownSpace):
        """The exact region of the model's obstacles, in cell units."""
        if model not in self._regions:
            reach, window = self._reach_polygon, self._window
            offset = (window[1].start, window[0].start)
            if model is UnknownSpace.FREE:
                self._regions[model] = shapely.intersection(cell_union(self.occupied[window], offset), reach)
            elif model is UnknownSpace.OBSTACLE:
                cells = shapely.intersection(cell_union(self.occupied[window] | self.unknown[window], offset), reach)
                self._regions[model] = shapely.union(cells, beyond_grid(self.grid, reach))
            else:
                raise ValueError(f"obstacles exist for the one-sided models only, not {model.value}")
        return self._regions[model]

    def obstacles(self, model: UnknownSpace, side: Side) -> tuple[PolygonObstacle, ...]:
        key = (model, side)
        if key not in self._obstacles:
            name = "occupied cells" if model is UnknownSpace.FREE else "occupied or unknown cells"
            self._obstacles[key] = region_obstacles(self.grid, self.region(model), side, name)
        return self._obstacles[key]

    def summary(self) -> dict:
        """The grid and what of it the arm can reach, for an answer's stats."""
        grid = self.grid
        return {"width": grid.width, "height": grid.height, "resolution": grid.resolution,
                "origin": [grid.origin_x, grid.origin_y, grid.origin_yaw],
                "thresholds": {"occupied": self.cells.occupied_threshold, "free": self.cells.free_threshold},
                "cells": self.cells.counts(),
                "within_reach": {"occupied": int(self.occupied.sum()), "unknown": int(self.unknown.sum())},
                "reach_m": self.reach}
