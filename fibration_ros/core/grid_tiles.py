"""Fixed tiles of the plane for a grid's obstacle regions: each tile's part of a region becomes
polygons of its own, so new cells change only the polygons of the tiles they lie in, and the
planner's stages are rebuilt only within reach of those (``stages/incremental``), not of a
merged region that spans the whole grid.

Tiles are squares about ``TileGrid.size_m`` wide in the grid's own frame, their edges on the
cell edges nearest whole multiples of it from the grid's origin, covering the square about the
base that holds the reach; a dense twin of a map (the same cells split evenly finer) has the same
tiles and so the same polygons. For a
region S (cell units: ``grid_obstacles.cell_union`` cut to the reach, with the plane beyond the
grid for the obstacle model) and a tile T:
- OUTER: S cut to T, grown by ROUNDING_MARGIN. Growing distributes over the union, so the tiles'
  pieces together are S grown: every cell square lies inside some piece (the safe side for
  what a trajectory is verified against).
- INNER: S cut to T grown by HALO_M, shrunk by ROUNDING_MARGIN, then cut to T grown by
  OVERLAP_M. A shrink moves nothing farther than its mitre reach (4 margins, far below HALO_M -
  OVERLAP_M), so within T grown by OVERLAP_M this is S shrunk itself: inside the cells (the safe
  side for what a proof uses). Neighbouring tiles' inner pieces overlap by 2 OVERLAP_M where S
  runs on across a tile's edge, so cutting S into tiles leaves no crack in it that a thin link
  could be taken to pass, and a wall keeps its proofs.
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from fibration_ros.core.grid_obstacles import (REACH_MARGIN, REACH_POLYGON_VERTICES, Side, beyond_grid, cell_union,
                                               obstacles_of, offset_region, placed_parts, reach_polygon,
                                               within_reach)
from fibration_ros.core.occupancy_grid import GridCells, OccupancyGrid, UnknownSpace
from fibration_ros.core.scene import PolygonObstacle

# (m) a tile's side, unless the reach asks for larger ones (MAX_TILES_ACROSS): a 1 % change of a
# 6 m map's cells (a 0.6 m object) touches a few tiles, and a tile holds few enough vertices
TILE_M = 0.5
# tiles across the reach's square at most: a long arm gets larger tiles, not more of them
MAX_TILES_ACROSS = 24
# (m) how far beyond its tile an inner piece's region is read, and how far the piece reaches
HALO_M = 1e-5
OVERLAP_M = 5e-6


class TileGrid:
    """The tiles about the base of a grid that hold a disk of ``radius`` m about the base, in
    cell units of the grid's frame: ``boxes`` (K, 4) [x0, y0, x1, y1], tile k at ``keys[k]``.
    Their edges are the cell edges nearest to whole multiples of ``size_m``, so a tile's cut runs
    along cell edges (exact, no sliver of a cell) and a dense twin, whose cells split the map's
    evenly, has the same tiles."""

    def __init__(self, grid: OccupancyGrid, radius: float):
        self.grid = grid
        self.size_m = max(TILE_M, 2 * radius / MAX_TILES_ACROSS)
        self.halo, self.overlap = HALO_M / grid.resolution, OVERLAP_M / grid.resolution
        base, extent = grid.to_grid(np.zeros(2)), radius / grid.resolution
        step = self.size_m / grid.resolution
        edges = []
        for axis in range(2):
            low, high = base[axis] - extent, base[axis] + extent
            # rounding moves an edge by up to half a cell, so the outermost multiples are taken
            # far enough out that their rounded edges still hold the square: math.floor(low)
            # - 0.5 rounds to at most floor(low), math.ceil(high) + 0.5 to at least ceil(high)
            first = min(math.floor(low / step), math.floor((math.floor(low) - 0.5) / step))
            last = max(math.floor(high / step) + 1, math.ceil((math.ceil(high) + 0.5) / step))
            k = np.arange(first, last + 1)
            edges.append(np.unique(np.round(k * step)))   # cells larger than a tile leave fewer edges
        self.edges = edges
        i, j = np.meshgrid(np.arange(len(edges[0]) - 1), np.arange(len(edges[1]) - 1), indexing="ij")
        self.shape = i.shape
        self.keys = np.stack([i.ravel(), j.ravel()], axis=1)
        self.boxes = np.stack([edges[0][i.ravel()], edges[1][j.ravel()], edges[0][i.ravel() + 1],
                               edges[1][j.ravel() + 1]], axis=1)

    def __len__(self) -> int:
        return len(self.keys)

    def box(self, index: int, grown: float = 0.0):
        x0, y0, x1, y1 = self.boxes[index]
        return shapely.box(x0 - grown, y0 - grown, x1 + grown, y1 + grown)

    def window(self, index: int) -> tuple[slice, slice]:
        """The rows and columns of the cells that meet tile ``index`` grown by the halo (its own
        and the ring of cells touching it)."""
        x0, y0, x1, y1 = (int(v) for v in self.boxes[index])
        height, width = self.grid.height, self.grid.width
        return (slice(min(max(y0 - 1, 0), height), min(max(y1 + 1, 0), height)),
                slice(min(max(x0 - 1, 0), width), min(max(x1 + 1, 0), width)))

    def inside_grid(self, index: int) -> bool:
        """Whether the tile grown by the halo lies within the grid (no unseen plane beyond it)."""
        x0, y0, x1, y1 = self.boxes[index]
        return x0 > 0 and y0 > 0 and x1 < self.grid.width and y1 < self.grid.height

    def touched(self, mask: np.ndarray) -> np.ndarray:
        """The tiles whose halo meets one of the True cells of the (height, width) ``mask``: the
        tile a cell lies in, and its neighbour where the cell lies on their common edge (sorted
        indices)."""
        rows, columns = np.nonzero(mask)
        spans = []
        for cells, axis in ((columns, 0), (rows, 1)):
            edges, count = self.edges[axis], self.shape[axis]
            inside = np.searchsorted(edges, cells, side="right") - 1
            first = np.where(np.isin(cells, edges), inside - 1, inside)      # on the tile's low edge
            last = np.where(np.isin(cells + 1, edges), inside + 1, inside)   # on its high edge
            spans.append((np.clip(first, 0, count - 1), np.clip(last, 0, count - 1),
                          (last >= 0) & (first <= count - 1)))
        (i0, i1, i_ok), (j0, j1, j_ok) = spans
        ok = i_ok & j_ok
        touched = np.zeros(self.shape, dtype=bool)
        for di in range(int((i1 - i0).max(initial=0)) + 1):   # two tiles per axis, three if one cell wide
            for dj in range(int((j1 - j0).max(initial=0)) + 1):
                hit = ok & (i0 + di <= i1) & (j0 + dj <= j1)
                touched[i0[hit] + di, j0[hit] + dj] = True
        return np.flatnonzero(touched.reshape(-1))


class TiledRegion:
    """One model's region (the True cells of ``mask`` cut to the ``reach`` polygon, with
    ``beyond``, the unseen plane beyond the grid, or None) as polygon obstacles per tile and
    side, built for every tile when first asked; ``updated`` keeps the tiles no changed cell
    touches."""

    def __init__(self, tiles: TileGrid, mask: np.ndarray, reach, beyond, name: str,
                 kept: dict | None = None):
        self.tiles, self.mask, self.reach, self.beyond, self.name = tiles, mask, reach, beyond, name
        self._pieces: dict[int, dict[Side, tuple[PolygonObstacle, ...]]] = dict(kept or {})
        self.kept = len(self._pieces)

    def updated(self, mask: np.ndarray) -> "TiledRegion":
        """The region of new cells of the same grid: the tiles no changed cell touches are kept."""
        stale = set(self.tiles.touched(mask != self.mask).tolist())
        kept = {index: pieces for index, pieces in self._pieces.items() if index not in stale}
        return TiledRegion(self.tiles, mask, self.reach, self.beyond, self.name, kept)

    @property
    def built(self) -> int:
        """Tiles built here (not kept from the region before)."""
        return len(self._pieces) - self.kept

    def obstacles(self, side: Side) -> tuple[PolygonObstacle, ...]:
        missing = [index for index in range(len(self.tiles)) if index not in self._pieces]
        if missing:
            self._pieces.update(self._build(np.asarray(missing)))
        return tuple(obstacle for index in range(len(self.tiles)) for obstacle in self._pieces[index][side])

    def _region(self, indices: np.ndarray):
        """The region about the tiles ``indices`` (cell units): the cells of the window that holds
        their halos, cut to the reach, and the plane beyond the grid."""
        windows = [self.tiles.window(index) for index in indices]
        rows = slice(min(w[0].start for w in windows), max(w[0].stop for w in windows))
        columns = slice(min(w[1].start for w in windows), max(w[1].stop for w in windows))
        region = shapely.intersection(cell_union(self.mask[rows, columns], (columns.start, rows.start)), self.reach)
        if self.beyond is not None:
            region = shapely.union(region, self.beyond)
        return region

    def _build(self, indices: np.ndarray) -> dict[int, dict[Side, tuple[PolygonObstacle, ...]]]:
        """The pieces of the tiles ``indices``, all at once: each part of the region cut to each
        tile it meets (an STRtree finds them), offset on its own (GEOS's buffer of the whole
        would merge the parts again), placed in the plane."""
        tiles, grid = self.tiles, self.tiles.grid
        parts = _polygons(self._region(indices))
        boxes = shapely.box(*tiles.boxes[indices].T)
        halos = shapely.box(*(tiles.boxes[indices] + np.array([-1, -1, 1, 1]) * tiles.halo).T)
        overlaps = shapely.box(*(tiles.boxes[indices] + np.array([-1, -1, 1, 1]) * tiles.overlap).T)
        tile, part = shapely.STRtree(parts).query(halos, predicate="intersects")
        # normalized after every cut: a tile's pieces do not depend on which other tiles were
        # built with it (a fresh build and an update give the same polygons)
        outer, outer_tile = _polygons(shapely.intersection(parts[part], boxes[tile]), tile)
        outer = shapely.normalize(offset_region(grid, outer, Side.OUTER))
        inner, inner_from = _polygons(shapely.intersection(parts[part], halos[tile]), tile)
        inner = offset_region(grid, inner, Side.INNER)
        inner, inner_tile = _polygons(shapely.intersection(inner, overlaps[inner_from]), inner_from)
        inner = shapely.normalize(inner)
        # a piece that reaches into the tile only by the overlap is its neighbour's
        mine = shapely.area(shapely.intersection(inner, boxes[inner_tile])) > 0
        inner, inner_tile = inner[mine], inner_tile[mine]
        built = {}
        for side, pieces, labels in ((Side.OUTER, outer, outer_tile), (Side.INNER, inner, inner_tile)):
            pieces, labels = placed_parts(grid, pieces, side, labels)
            for position, index in enumerate(indices):
                own = pieces[labels == position]
                own = own[np.lexsort(shapely.bounds(own).T[::-1])]   # in an order of their own
                i, j = tiles.keys[index]
                built.setdefault(int(index), {})[side] = obstacles_of(
                    own, [f"{self.name}, tile {i},{j}, {k + 1}" for k in range(len(own))])
        return built


def _polygons(geometries, labels=None):
    """The polygons of positive area among the parts of ``geometries`` (a cut along a region's
    edge leaves lines and points, which hold no cell), with the label of the geometry each came
    from when ``labels`` are given."""
    parts, index = shapely.get_parts(shapely.normalize(np.atleast_1d(geometries)), return_index=True)
    nested, within = shapely.get_parts(parts, return_index=True)   # a collection's own parts
    index = index[within]
    keep = (shapely.get_type_id(nested) == 3) & (shapely.area(nested) > 0)
    if labels is None:
        return nested[keep]
    return nested[keep], np.asarray(labels, dtype=np.int64)[index[keep]]


class GridObstacles:
    """A classified grid's obstacles for an arm that reaches ``reach`` m from the base (its
    length plus its link radius): the cells within that reach, merged, per model of the unknown
    space and side, tile by tile, each built once when first asked.

    ``obstacles(UnknownSpace.FREE, side)``: the occupied cells; ``obstacles(UnknownSpace.OBSTACLE,
    side)``: the occupied and the unknown cells and the unseen plane beyond the grid.
    ``updated(cells)``: the obstacles of new cells, keeping every tile no changed cell touches.
    """

    def __init__(self, cells: GridCells, reach: float, previous: "GridObstacles | None" = None):
        self.cells = cells
        self.grid = cells.grid
        self._arm_reach = reach
        self.reach = reach + REACH_MARGIN
        reach_cut = reach_polygon(self.grid, self.reach)
        # every cell meeting the reach polygon, so that cutting to it leaves the same region
        # however finely the cells split
        radius = self.reach / math.cos(math.pi / REACH_POLYGON_VERTICES) * (1 + 1e-6)
        near = within_reach(self.grid, radius)
        self.occupied = cells.occupied & near
        self.unknown = cells.unknown & near
        masks = {UnknownSpace.FREE: self.occupied, UnknownSpace.OBSTACLE: self.occupied | self.unknown}
        if previous is not None and previous.same_tiles(self.grid, reach):
            self.tiles = previous.tiles
            self._regions = {model: region.updated(masks[model]) for model, region in previous._regions.items()}
        else:
            self.tiles = TileGrid(self.grid, radius)
            beyond = beyond_grid(self.grid, reach_cut)
            self._regions = {
                UnknownSpace.FREE: TiledRegion(self.tiles, masks[UnknownSpace.FREE], reach_cut, None, "occupied cells"),
                UnknownSpace.OBSTACLE: TiledRegion(self.tiles, masks[UnknownSpace.OBSTACLE], reach_cut, beyond,
                                                   "occupied or unknown cells")}
        self._obstacles: dict[tuple[UnknownSpace, Side], tuple[PolygonObstacle, ...]] = {}

    def same_tiles(self, grid: OccupancyGrid, reach: float) -> bool:
        """Whether a grid of this one's size and place, for an arm of this reach, has these tiles."""
        return (reach == self._arm_reach and (grid.resolution, grid.origin_x, grid.origin_y, grid.origin_yaw, grid.width,
                                         grid.height) == (self.grid.resolution, self.grid.origin_x, self.grid.origin_y,
                                                          self.grid.origin_yaw, self.grid.width, self.grid.height))

    def updated(self, cells: GridCells) -> "GridObstacles":
        return GridObstacles(cells, self._arm_reach, previous=self)

    def obstacles(self, model: UnknownSpace, side: Side) -> tuple[PolygonObstacle, ...]:
        if model not in self._regions:
            raise ValueError(f"obstacles exist for the one-sided models only, not {model.value}")
        key = (model, side)
        if key not in self._obstacles:
            self._obstacles[key] = self._regions[model].obstacles(side)
        return self._obstacles[key]

    def summary(self) -> dict:
        """The grid and what of it the arm can reach, for an answer's stats."""
        grid = self.grid
        return {"width": grid.width, "height": grid.height, "resolution": grid.resolution,
                "origin": [grid.origin_x, grid.origin_y, grid.origin_yaw],
                "thresholds": {"occupied": self.cells.occupied_threshold, "free": self.cells.free_threshold},
                "cells": self.cells.counts(),
                "within_reach": {"occupied": int(self.occupied.sum()), "unknown": int(self.unknown.sum())},
                "reach_m": self.reach,
                "tiles": {"size_m": self.tiles.size_m, "count": len(self.tiles),
                          **{f"{model.value}_model_built": region.built for model, region in self._regions.items()}}}
