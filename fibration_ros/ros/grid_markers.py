"""An occupancy grid as ~/markers draws it: its occupied and its unknown cells within the arm's
reach (the cells the planner reads), and the cells an answer's motion crosses (the unknown cells
of a ``depends_on_unknown_space`` motion, or the occupied ones the start lies in), each one
TRIANGLE_LIST of merged rectangles.

Cheap by construction: the cells are merged into rectangles (runs of a row, repeated over rows),
so a wall or a block is two triangles; where speckle still leaves more than MAX_RECTANGLES, the
picture is drawn in blocks of 2 x 2, 4 x 4, ... cells, a block shown when any of its cells is
(a display that shows more, never less, of each class)."""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from fibration_ros.core.grid_obstacles import cell_rectangles, within_reach
from fibration_ros.core.occupancy_grid import OccupancyGrid, classify

OCCUPIED = ColorRGBA(r=0.35, g=0.1, b=0.1, a=0.85)
UNKNOWN = ColorRGBA(r=0.55, g=0.55, b=0.65, a=0.5)
CROSSED = ColorRGBA(r=1.0, g=0.6, b=0.0, a=0.9)
# rectangles per marker at most: a few times the stage workspaces' (rclpy converts per point)
MAX_RECTANGLES = 4000


def _triangles(grid: OccupancyGrid, rectangles: np.ndarray, block: int, z: float) -> list[Point]:
    """Two triangles per [column0, row0, column1, row1) rectangle (in blocks of ``block`` cells),
    counter-clockwise seen from +z, placed in the plane by the grid's origin and yaw."""
    c0, r0, c1, r1 = (np.asarray(rectangles, dtype=float) * block).T
    c1, r1 = np.minimum(c1, grid.width), np.minimum(r1, grid.height)
    corners = np.stack([np.stack([c0, r0], 1), np.stack([c1, r0], 1), np.stack([c1, r1], 1),
                        np.stack([c0, r0], 1), np.stack([c1, r1], 1), np.stack([c0, r1], 1)], axis=1)
    xs, ys = grid.to_plane(corners.reshape(-1, 2)).T
    return [Point(x=x, y=y, z=z) for x, y in zip(xs.tolist(), ys.tolist())]


def _pooled(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """The mask's rectangles, in blocks of cells doubled until at most MAX_RECTANGLES remain."""
    block = 1
    rectangles = cell_rectangles(mask)
    while len(rectangles) > MAX_RECTANGLES:
        height, width = -(-mask.shape[0] // 2), -(-mask.shape[1] // 2)
        padded = np.zeros((2 * height, 2 * width), dtype=bool)
        padded[:mask.shape[0], :mask.shape[1]] = mask
        mask = padded.reshape(height, 2, width, 2).any(axis=(1, 3))
        block *= 2
        rectangles = cell_rectangles(mask)
    return rectangles, block


def _cells_marker(frame_id: str, stamp, grid: OccupancyGrid, ns: str, rectangles: np.ndarray, block: int,
                  color: ColorRGBA, z: float) -> Marker:
    marker = Marker(ns=ns, id=0, type=Marker.TRIANGLE_LIST, action=Marker.ADD, color=color)
    marker.header.frame_id = frame_id
    marker.header.stamp = stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = 1.0
    marker.points = _triangles(grid, rectangles, block, z)
    return marker


def grid_markers(frame_id: str, stamp, grid: OccupancyGrid, occupied_threshold: int, free_threshold: int,
                 reach: float) -> list[Marker]:
    """The grid's occupied and unknown cells within ``reach`` (m) of the base
    (``grid_occupied``, ``grid_unknown``); a class with no cell there has no marker."""
    cells = classify(grid, occupied_threshold, free_threshold)
    near = within_reach(grid, reach)
    markers = []
    for ns, mask, color, z in (("grid_occupied", cells.occupied, OCCUPIED, 0.0),
                               ("grid_unknown", cells.unknown, UNKNOWN, -0.002)):
        rectangles, block = _pooled(mask & near)
        if len(rectangles):
            markers.append(_cells_marker(frame_id, stamp, grid, ns, rectangles, block, color, z))
    return markers


def crossed_markers(frame_id: str, stamp, grid: OccupancyGrid, rectangles) -> list[Marker]:
    """The cells an answer's motion crosses (``Outcome.marked_cells``), above the grid
    (``grid_crossed``)."""
    if not rectangles:
        return []
    return [_cells_marker(frame_id, stamp, grid, "grid_crossed", np.asarray(rectangles), 1, CROSSED, 0.004)]
