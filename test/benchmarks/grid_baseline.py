"""Resolution-complete baseline: breadth-first search on the full T^n grid (N cells per joint).

Every one of the N^n cell centres is classified with the independent checker's exact predicate
(link segment within link_radius of a closed obstacle). Link k depends only on q_1..q_k, so its
occupancy is computed once on the T^k grid and broadcast: N + N^2 + ... + N^n link checks in all,
which is still dominated by the N^n checks of the last link. The search is a vectorized BFS
wavefront with wrap-around neighbours; it stops at the first cell whose tip is within
GOAL_RADIUS of the goal, then closes the gap with a damped least-squares IK step. The path
(start -> nearest cell centre -> ... -> IK configuration) counts only if the independent checker
accepts it; exhausting the start's grid component is "no path at this N", not a proof.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import shapely

from fibration_ros.core.scene import Circle, PolygonObstacle, Query, Scene

GOAL_RADIUS = 0.1  # metres: cells this close to the goal try the final IK step
MEMORY_CELLS = 64 ** 4  # largest grid attempted (about 17 M cells, a few hundred MB)


class SegmentPredicate:
    """Which segments (S, 2) -> (S, 2) meet a closed obstacle grown by the link radius."""

    def __init__(self, scene: Scene):
        self.radius = float(scene.arm.link_radius)
        circles = [o for o in scene.obstacles if isinstance(o, Circle)]
        self.centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.reach = np.array([c.radius for c in circles], dtype=float) + self.radius
        self.polygons = [shapely.Polygon(p.shell, p.holes)
                         for p in scene.obstacles if isinstance(p, PolygonObstacle)]
        for polygon in self.polygons:
            shapely.prepare(polygon)
        self.boxes = [np.array(p.bounds) + np.array([-1, -1, 1, 1]) * self.radius
                      for p in self.polygons]

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        hit = np.zeros(len(a), dtype=bool)
        ab = b - a
        length2 = np.einsum("sd,sd->s", ab, ab)
        for center, reach in zip(self.centers, self.reach):
            t = np.clip(((center - a) * ab).sum(axis=1) / length2, 0.0, 1.0)
            gap = a + t[:, None] * ab - center
            hit |= np.einsum("sd,sd->s", gap, gap) <= reach * reach
        low, high = np.minimum(a, b), np.maximum(a, b)
        for polygon, box in zip(self.polygons, self.boxes):
            # Only segments whose bounding box meets the polygon's need the exact test.
            near = ~hit & (high[:, 0] >= box[0]) & (low[:, 0] <= box[2]) & \
                (high[:, 1] >= box[1]) & (low[:, 1] <= box[3])
            index = np.flatnonzero(near)
            if len(index):
                lines = shapely.linestrings(np.stack([a[index], b[index]], axis=1))
                exact = (shapely.dwithin(lines, polygon, self.radius) if self.radius > 0
                         else shapely.intersects(lines, polygon))
                hit[index[exact]] = True
        return hit


@dataclass
class GridRun:
    outcome: str             # "feasible" (to be checked) | "no_path" | "too_large"
    time_s: float
    link_checks: int
    cells: int
    positions: np.ndarray | None = None
    detail: str = ""


def angles(N: int) -> np.ndarray:
    return -math.pi + (np.arange(N) + 0.5) * 2 * math.pi / N


def occupancy(scene: Scene, N: int) -> tuple[np.ndarray, int]:
    """(N,)*n boolean grid of blocked cell centres, and the number of link checks made."""
    lengths = np.asarray(scene.arm.link_lengths)
    n = len(lengths)
    predicate = SegmentPredicate(scene)
    grid = angles(N)
    blocked = np.zeros((N,) * n, dtype=bool)
    # Pivot positions and absolute angles of link k over the T^(k-1) grid of q_1..q_(k-1).
    pivot = np.zeros((1, 2))
    heading = np.zeros(1)
    checks = 0
    for k in range(n):
        absolute = (heading[:, None] + grid[None, :]).reshape(-1)
        start = np.repeat(pivot, N, axis=0)
        end = start + lengths[k] * np.stack([np.cos(absolute), np.sin(absolute)], axis=1)
        hit = np.concatenate([predicate.blocked(start[i:i + 2 ** 20], end[i:i + 2 ** 20])
                              for i in range(0, len(start), 2 ** 20)])
        checks += len(hit)
        blocked |= hit.reshape((N,) * (k + 1) + (1,) * (n - k - 1))
        pivot, heading = end, absolute
    return blocked, checks


def tips(scene: Scene, N: int) -> np.ndarray:
    lengths = np.asarray(scene.arm.link_lengths)
    grid = angles(N)
    tip = np.zeros((1, 2))
    heading = np.zeros(1)
    for length in lengths:
        heading = (heading[:, None] + grid[None, :]).reshape(-1)
        tip = np.repeat(tip, N, axis=0) + length * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    return tip.reshape((N,) * len(lengths) + (2,))


def _ik(lengths, q, goal, iterations=200) -> np.ndarray:
    """Damped least squares from q until the tip is on the goal (a small, local joint move)."""
    q = q.copy()
    for _ in range(iterations):
        absolute = np.cumsum(q)
        steps = lengths[:, None] * np.stack([np.cos(absolute), np.sin(absolute)], axis=1)
        error = goal - steps.sum(axis=0)
        if np.hypot(*error) < 1e-6:
            break
        # d tip / d q_i = sum_{k>=i} of the perpendicular of link k.
        tail = np.cumsum(steps[::-1], axis=0)[::-1]
        jacobian = np.stack([-tail[:, 1], tail[:, 0]])
        q += jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-4 * np.eye(2), error)
    return q


def plan(scene: Scene, query: Query, N: int = 64) -> GridRun:
    n = scene.arm.n
    cells = N ** n
    if cells > MEMORY_CELLS:
        return GridRun("too_large", 0.0, 0, cells, detail=f"{N}^{n} = {cells:.3g} cells")
    began = time.perf_counter()
    blocked, checks = occupancy(scene, N)
    step = 2 * math.pi / N
    start_cell = tuple(int(v) for v in np.floor((np.mod(np.asarray(query.start) + math.pi,
                                                        2 * math.pi)) / step).astype(int) % N)
    if blocked[start_cell]:
        return GridRun("no_path", time.perf_counter() - began, checks, cells,
                       detail="the start's cell centre collides")
    near_goal = np.linalg.norm(tips(scene, N) - np.asarray(query.goal), axis=-1) <= GOAL_RADIUS
    free = ~blocked
    distance = np.full(blocked.shape, -1, dtype=np.int32)
    distance[start_cell] = 0
    frontier = np.zeros(blocked.shape, dtype=bool)
    frontier[start_cell] = True
    layer = 0
    reached = None
    while frontier.any():
        hits = frontier & near_goal
        if hits.any():
            reached = tuple(np.argwhere(hits)[0])
            break
        grown = np.zeros_like(frontier)
        for axis in range(n):
            grown |= np.roll(frontier, 1, axis) | np.roll(frontier, -1, axis)
        frontier = grown & free & (distance < 0)
        layer += 1
        distance[frontier] = layer
    if reached is None:
        return GridRun("no_path", time.perf_counter() - began, checks, cells,
                       detail=f"start component of {int((distance >= 0).sum())} cells exhausted")
    path = [reached]
    while distance[path[-1]] > 0:  # walk back down the BFS layers
        here = np.array(path[-1])
        for axis in range(n):
            for delta in (1, -1):
                there = here.copy()
                there[axis] = (there[axis] + delta) % N
                if distance[tuple(there)] == distance[tuple(here)] - 1:
                    break
            else:
                continue
            break
        path.append(tuple(there))
    centers = angles(N)[np.array(path[::-1])]
    lengths = np.asarray(scene.arm.link_lengths)
    final = _ik(lengths, centers[-1], np.asarray(query.goal))
    positions = np.unwrap(np.vstack([query.start, centers, final]), axis=0)
    positions += np.asarray(query.start) - positions[0]
    return GridRun("feasible", time.perf_counter() - began, checks, cells, positions,
                   f"{len(path)} cells")
