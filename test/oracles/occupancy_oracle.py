"""An independent oracle for arms among occupancy-grid cells: the whole-torus conservative grid of
``torus_oracle`` with the obstacle test done on the cell squares themselves.

It shares no code with the planner: it classifies the cell values itself, never merges cells
into polygons, and measures every distance between a link and the squares with its own exact
point-square and segment-square distances, in the grid's own frame (cell units; the links are
moved into it, which preserves distances up to the resolution's scale).

A torus cell is certainly blocked when some point of some link lies deeper than its bound b_k
inside the union of the obstacle squares grown by the link radius (depth measured at points
along the link no further apart than half a grid cell: a lower bound on the deepest), and
certainly free when every link's distance to every obstacle square exceeds b_k plus the link
radius. The answers are ``torus_oracle``'s (the same flood fills): ``feasible`` along certainly
free cells, ``infeasible`` when the start's component of cells not certainly blocked holds no
cell that may reach the goal. The plane outside the grid is not modelled: the grid must cover
the arm's reach (``decide_cells`` refuses one that does not).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from oracles.torus_oracle import BLOCKED, FREE, MARGIN, MAY_REACH, REACHING, _nb_point_segment_distance, verdict


@numba.njit(cache=True, inline="always")
def _point_square(px, py, i, j):
    """Distance from a point to the closed square [i, i + 1] x [j, j + 1]."""
    dx = max(i - px, 0.0, px - i - 1.0)
    dy = max(j - py, 0.0, py - j - 1.0)
    return math.hypot(dx, dy)


@numba.njit(cache=True, inline="always")
def _segment_meets_square(ax, ay, bx, by, i, j):
    """Liang-Barsky: does the segment meet the closed square?"""
    t0, t1 = 0.0, 1.0
    dx, dy = bx - ax, by - ay
    for p, q in ((-dx, ax - i), (dx, i + 1.0 - ax), (-dy, ay - j), (dy, j + 1.0 - ay)):
        if p == 0.0:
            if q < 0.0:
                return False
        else:
            r = q / p
            if p < 0.0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                return False
    return True


@numba.njit(cache=True, inline="always")
def _segment_square(ax, ay, bx, by, i, j):
    """Distance between a segment and a closed square: 0 when they meet, else the least of the
    endpoints' distances to the square and the corners' distances to the segment (two disjoint
    convex sets are nearest at a vertex of one of them)."""
    i, j = float(i), float(j)
    if _segment_meets_square(ax, ay, bx, by, i, j):
        return 0.0
    best = min(_point_square(ax, ay, i, j), _point_square(bx, by, i, j))
    for ci in (i, i + 1.0):
        for cj in (j, j + 1.0):
            best = min(best, _nb_point_segment_distance(ci, cj, ax, ay, bx, by))
    return best


@numba.njit(cache=True, inline="always")
def _blocked(blocked, ci, cj):
    """Squares outside the grid are free (the grid must cover the reach)."""
    height, width = blocked.shape
    return 0 <= ci < width and 0 <= cj < height and blocked[cj, ci]


@numba.njit(cache=True)
def _depth_exceeds(px, py, blocked, limit):
    """Does the point lie deeper than ``limit`` (cell units, possibly negative) inside the union U
    of the blocked squares? In U its depth is its distance to the unblocked squares; outside, minus
    its distance to U."""
    i, j = int(math.floor(px)), int(math.floor(py))
    inside = False
    for ci in range(i - 1, i + 1):   # its square, and those whose boundary it may lie on
        for cj in range(j - 1, j + 1):
            if _blocked(blocked, ci, cj) and _point_square(px, py, ci, cj) == 0.0:
                inside = True
    if inside and limit < 0.0:
        return True
    if not inside and limit >= 0.0:
        return False
    window = int(math.ceil(abs(limit))) + 1
    for ci in range(i - window, i + window + 1):
        for cj in range(j - window, j + window + 1):
            if _blocked(blocked, ci, cj) == inside:
                continue
            distance = _point_square(px, py, ci, cj)
            if inside and distance <= limit:
                return False
            if not inside and distance < -limit:
                return True
    return inside


@numba.njit(cache=True)
def _segment_status(ax, ay, bx, by, blocked, bound, radius):
    """BLOCKED when a point of the segment lies deeper than ``bound`` inside the squares grown by
    ``radius``, FREE when the segment is farther than ``bound + radius`` from every square."""
    length = math.hypot(bx - ax, by - ay)
    samples = int(math.ceil(2.0 * length)) + 1
    for s in range(samples + 1):
        t = s / samples
        if _depth_exceeds(ax + t * (bx - ax), ay + t * (by - ay), blocked, bound - radius):
            return BLOCKED
    height, width = blocked.shape
    reach = bound + radius
    i0 = max(int(math.floor(min(ax, bx) - reach)) - 1, 0)
    i1 = min(int(math.ceil(max(ax, bx) + reach)) + 1, width)
    j0 = max(int(math.floor(min(ay, by) - reach)) - 1, 0)
    j1 = min(int(math.ceil(max(ay, by) + reach)) + 1, height)
    for cj in range(j0, j1):
        for ci in range(i0, i1):
            if blocked[cj, ci] and _segment_square(ax, ay, bx, by, ci, cj) <= reach:
                return 0
    return FREE
@numba.njit(cache=True)
def _link_cells(status, pivot_x, pivot_y, phi, centres, length, bound, last, goal, reach_below, may_reach_upto,
                blocked, frame, radius):
    """Link k over the torus cells of joints 1..k+1 (``torus_oracle._nb_link`` with the squares'
    test): ``status`` (cells of joints 1..k) gains one axis; the last link marks the goal bits."""
    ox, oy, cos_yaw, sin_yaw, resolution = frame[0], frame[1], frame[2], frame[3], frame[4]
    N = centres.size
    out = np.empty(status.size * N, dtype=np.uint8)
    size = 1 if last else out.size
    next_x, next_y, next_phi = np.empty(size), np.empty(size), np.empty(size)
    for p in range(status.size):
        x, y = pivot_x[p], pivot_y[p]
        ax = (cos_yaw * (x - ox) + sin_yaw * (y - oy)) / resolution
        ay = (-sin_yaw * (x - ox) + cos_yaw * (y - oy)) / resolution
        for j in range(N):
            cell = p * N + j
            angle = phi[p] + centres[j]
            bx, by = x + length * math.cos(angle), y + length * math.sin(angle)
            if not last:
                next_x[cell], next_y[cell], next_phi[cell] = bx, by, angle
            if status[p] & BLOCKED:
                out[cell] = BLOCKED
                continue
            gx = (cos_yaw * (bx - ox) + sin_yaw * (by - oy)) / resolution
            gy = (-sin_yaw * (bx - ox) + cos_yaw * (by - oy)) / resolution
            here = _segment_status(ax, ay, gx, gy, blocked, bound / resolution, radius / resolution)
            value = here if here == BLOCKED else (status[p] & here)
            if last and value != BLOCKED:
                distance = math.hypot(bx - goal[0], by - goal[1])
                if value & FREE and distance < reach_below:
                    value |= REACHING
                if distance <= may_reach_upto:
                    value |= MAY_REACH
            out[cell] = value
    return out, next_x, next_y, next_phi


def covers_reach(grid_shape, resolution, origin, reach) -> bool:
    """Does the grid hold the disk of ``reach`` about the base?"""
    x, y, yaw = origin
    bx = (math.cos(yaw) * -x + math.sin(yaw) * -y) / resolution
    by = (-math.sin(yaw) * -x + math.cos(yaw) * -y) / resolution
    radius = reach / resolution
    height, width = grid_shape
    return radius <= bx <= width - radius and radius <= by <= height - radius


def decide_cells(arm, query, blocked, resolution, origin, cells_per_joint=96) -> str | None:
    """"feasible", "infeasible" or None for a point goal among the True squares of ``blocked``
    ((height, width), row 0 at ``origin`` = (x, y, yaw)); joint limits are not modelled (None)."""
    if any(limit is not None for limit in arm.joint_limits) or query.kind != "point":
        return None
    lengths = np.asarray(arm.link_lengths, dtype=float)
    n, N = len(lengths), cells_per_joint
    h = math.pi / N
    bounds = [h * sum(lengths[i:k + 1].sum() for i in range(k + 1)) for k in range(n)]
    if not covers_reach(blocked.shape, resolution, origin, lengths.sum() + arm.link_radius + bounds[-1] + 1e-6):
        raise ValueError("the grid must cover the arm's reach: the oracle does not model the plane beyond it")
    frame = np.array([origin[0], origin[1], math.cos(origin[2]), math.sin(origin[2]), resolution])
    centres = -math.pi + (np.arange(N) + 0.5) * 2 * h
    status = np.full(1, FREE, dtype=np.uint8)
    pivot_x, pivot_y, phi = np.zeros(1), np.zeros(1), np.zeros(1)
    goal = np.asarray(query.goal, dtype=float)
    for k in range(n):
        status, pivot_x, pivot_y, phi = _link_cells(
            status, pivot_x, pivot_y, phi, centres, lengths[k], bounds[k] + MARGIN, k == n - 1, goal,
            query.goal_tolerance - MARGIN, query.goal_tolerance + bounds[-1] + MARGIN, np.ascontiguousarray(blocked),
            frame, float(arm.link_radius))
    return verdict(status, n, N, query.start)


def cell_classes(data, occupied_threshold=65, free_threshold=25):
    """(occupied, unknown) masks of message values: >= occupied_threshold occupied, 0..free_threshold
    free, -1 and the rest unknown."""
    data = np.asarray(data)
    occupied = data >= occupied_threshold
    return occupied, ~occupied & ((data < 0) | (data > free_threshold))


def two_sided_label(arm, query, data, resolution, origin, cells_per_joint=96) -> str | None:
    """"feasible" (a motion clear of every occupied and unknown square), "infeasible" (none even with
    every unknown square free), "unknown" (one with them free, none with them occupied), or None."""
    occupied, unknown = cell_classes(data)
    with_obstacles = decide_cells(arm, query, occupied | unknown, resolution, origin, cells_per_joint)
    if with_obstacles == "feasible":
        return "feasible"
    with_free = decide_cells(arm, query, occupied, resolution, origin, cells_per_joint)
    if with_free == "infeasible":
        return "infeasible"
    if with_free == "feasible" and with_obstacles == "infeasible":
        return "unknown"
    return None
