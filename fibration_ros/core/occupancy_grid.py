"""Occupancy grids: obstacles as a sensor gives them, in the fields of ``nav_msgs/msg/OccupancyGrid``.

A grid is ``width`` x ``height`` square cells ``resolution`` m wide. Cell (row, column) is the
closed square [column, column + 1] x [row, row + 1] in cell units, placed in the plane by the
origin: its position is the lower-left corner of cell (0, 0) and its yaw turns the grid about
it. ``data`` is row-major, row 0 at the origin, one value per cell: -1 unknown, else an
occupancy 0..100. ``classify`` splits the cells by two thresholds into occupied, free and
unknown; ``UnknownSpace`` says what the unknown cells count as when planning.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from fibration_ros.core.scene import MAX_COORDINATE, SceneError, _finite

DEFAULT_OCCUPIED_THRESHOLD = 65
DEFAULT_FREE_THRESHOLD = 25
# (m) finer cells are no sensor's (a unit error); far finer ones (1e-150 m) overflow the cell
# units the cells are merged in
MIN_RESOLUTION = 1e-6
# a grid of more cells (8192 x 8192) is refused: reading it alone takes about 0.6 GB
MAX_GRID_CELLS = 8192 * 8192


class UnknownSpace(str, Enum):
    """What the unknown cells count as. ``two_sided``: an answer must hold whatever they hold (a
    trajectory avoids them, a proof lets them all be free); ``obstacle`` and ``free``: the
    one-sided models, every unknown cell occupied or every one free."""

    TWO_SIDED = "two_sided"
    OBSTACLE = "obstacle"
    FREE = "free"


def unknown_space(value: Any) -> UnknownSpace:
    """The model named by ``value``; anything else refused with the names that work."""
    try:
        return UnknownSpace(value)
    except ValueError:
        names = ", ".join(model.value for model in UnknownSpace)
        raise SceneError(f"unknown_space must be one of {names}, got {value!r}") from None


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A validated grid (build it with ``occupancy_grid``); ``data`` is a read-only (height,
    width) int8 array, row 0 at the origin."""

    resolution: float
    origin_x: float
    origin_y: float
    origin_yaw: float
    data: np.ndarray

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    def to_grid(self, points) -> np.ndarray:
        """(..., 2) points of the plane in cell units of the grid's own frame."""
        cos, sin = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
        shifted = np.asarray(points, dtype=float) - (self.origin_x, self.origin_y)
        return np.stack([cos * shifted[..., 0] + sin * shifted[..., 1],
                         -sin * shifted[..., 0] + cos * shifted[..., 1]], axis=-1) / self.resolution

    def to_plane(self, points) -> np.ndarray:
        """(..., 2) points in cell units of the grid's frame, placed in the plane (m)."""
        cos, sin = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
        scaled = np.asarray(points, dtype=float) * self.resolution
        return np.stack([self.origin_x + cos * scaled[..., 0] - sin * scaled[..., 1],
                         self.origin_y + sin * scaled[..., 0] + cos * scaled[..., 1]], axis=-1)

    def __eq__(self, other) -> bool:
        if not isinstance(other, OccupancyGrid):
            return NotImplemented
        return ((self.resolution, self.origin_x, self.origin_y, self.origin_yaw)
                == (other.resolution, other.origin_x, other.origin_y, other.origin_yaw)
                and np.array_equal(self.data, other.data))

    def __hash__(self) -> int:
        return hash((self.resolution, self.origin_x, self.origin_y, self.origin_yaw, self.data.shape,
                     self.data.tobytes()))


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool):   # YAML's true is no resolution
        raise SceneError(f"occupancy grid {what} must be a number, got {value!r}")
    return _finite(value, f"occupancy grid {what}")


def _count(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise SceneError(f"occupancy grid {what} must be a positive whole number of cells, got {value!r}")
    return int(value)


def _cell_values(data: Any, width: int, height: int) -> np.ndarray:
    if isinstance(data, (bytes, bytearray, memoryview)):
        values = np.frombuffer(bytes(data), dtype=np.int8)   # the message's int8[] as raw bytes
    else:
        try:
            values = np.asarray(data)
        except (TypeError, ValueError):
            raise SceneError("occupancy grid data must be a list of whole numbers -1..100") from None
    if values.shape == (height, width):   # already rows (a map image read here)
        values = values.reshape(-1)
    if values.ndim != 1:
        raise SceneError(f"occupancy grid data must be a flat list of width x height values, got shape "
                         f"{values.shape}")
    if len(values) != width * height:
        raise SceneError(f"occupancy grid data has {len(values)} values but width x height is "
                         f"{width} x {height} = {width * height}")
    if values.dtype.kind not in "iu":
        if values.dtype.kind != "f" or not np.isfinite(values).all() or (values != np.round(values)).any():
            raise SceneError("occupancy grid data must be whole numbers -1..100 (-1 unknown)")
    bad = (values < -1) | (values > 100)
    if bad.any():
        index = int(np.argmax(bad))
        raise SceneError(f"occupancy grid data[{index}] = {values[index]} is outside -1..100 "
                         f"({int(bad.sum())} values are)")
    cells = values.astype(np.int8).reshape(height, width)
    cells.setflags(write=False)
    return cells


def occupancy_grid(resolution: Any, origin: Any, width: Any, height: Any, data: Any) -> OccupancyGrid:
    """The grid of the message's fields: ``resolution`` (m per cell, finite and positive),
    ``origin`` (x, y, yaw: m, m, rad, finite), ``width`` and ``height`` (cells), ``data``
    (width x height values -1..100, row-major, row 0 at the origin). Anything else is refused
    with a ``SceneError`` that names the field."""
    resolution = _number(resolution, "resolution")
    if resolution <= 0:
        raise SceneError(f"occupancy grid resolution must be positive, got {resolution}")
    if resolution < MIN_RESOLUTION:
        raise SceneError(f"occupancy grid resolution must be at least {MIN_RESOLUTION:g} m, got {resolution:g} "
                         "(a unit error?)")
    if not isinstance(origin, (list, tuple, np.ndarray)) or len(origin) != 3:
        raise SceneError(f"occupancy grid origin must be [x, y, yaw], got {origin!r}")
    x, y, yaw = (_number(v, f"origin {name}") for v, name in zip(origin, ("x", "y", "yaw")))
    width, height = _count(width, "width"), _count(height, "height")
    if width * height > MAX_GRID_CELLS:
        raise SceneError(f"occupancy grid has {width} x {height} cells, more than the {MAX_GRID_CELLS} this "
                         f"planner reads (crop the map to the arm's workcell)")
    far = math.hypot(x, y) + resolution * math.hypot(width, height)
    if far > MAX_COORDINATE:
        raise SceneError(f"occupancy grid reaches {far:g} m from the base, beyond {MAX_COORDINATE:g} m "
                         "(a unit error?)")
    return OccupancyGrid(resolution, x, y, yaw, _cell_values(data, width, height))


@dataclass(frozen=True, eq=False)
class GridCells:
    """The classes of a grid's cells: ``occupied`` and ``unknown`` (height, width) masks; every
    other cell is free."""

    grid: OccupancyGrid
    occupied: np.ndarray
    unknown: np.ndarray
    occupied_threshold: int
    free_threshold: int

    def counts(self) -> dict:
        occupied, unknown = int(self.occupied.sum()), int(self.unknown.sum())
        return {"occupied": occupied, "unknown": unknown, "free": self.occupied.size - occupied - unknown}


def thresholds(occupied_threshold: Any = DEFAULT_OCCUPIED_THRESHOLD,
               free_threshold: Any = DEFAULT_FREE_THRESHOLD) -> tuple[int, int]:
    """The two thresholds checked: whole numbers with 0 <= free_threshold < occupied_threshold <= 100."""
    values = []
    for value, name in ((occupied_threshold, "occupied_threshold"), (free_threshold, "free_threshold")):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise SceneError(f"{name} must be a whole number 0..100, got {value!r}")
        values.append(int(value))
    occupied, free = values
    if not 0 <= free < occupied <= 100:
        raise SceneError(f"the thresholds need 0 <= free_threshold < occupied_threshold <= 100, "
                         f"got free_threshold {free}, occupied_threshold {occupied}")
    return occupied, free


def classify(grid: OccupancyGrid, occupied_threshold: Any = DEFAULT_OCCUPIED_THRESHOLD,
             free_threshold: Any = DEFAULT_FREE_THRESHOLD) -> GridCells:
    """Values at or above ``occupied_threshold`` are occupied, 0..``free_threshold`` free, and -1
    and everything between unknown: a cell the sensor was not sure of counts as unseen."""
    occupied_threshold, free_threshold = thresholds(occupied_threshold, free_threshold)
    data = grid.data
    occupied = data >= occupied_threshold
    unknown = ~occupied & ((data < 0) | (data > free_threshold))
    return GridCells(grid, occupied, unknown, occupied_threshold, free_threshold)
