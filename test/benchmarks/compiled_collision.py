"""The independent checker's collision predicate, compiled with numba (benchmark-only; needs `numba`).

OMPL at its best has a compiled collision checker; this is ours for it. It decides exactly what
test/oracles/independent_checker.py decides for one configuration: a link segment collides when its
distance to a circle's disk or to a polygon's closed region (shell minus holes) is at most the
link radius. test/benchmarks/test_bench_peer.py checks the two agree on random configurations.

- ``collides(q)``: one configuration.
- ``motion_free(q1, q2, step)``: the straight joint-space motion q1 -> q2, checked at states so
  close that no arm point moves more than ``step`` between neighbours (moving joint i by dq moves
  every point beyond it by at most |dq| R_i, R_i the chain length from joint i to the tip). States
  are visited coarse to fine, as OMPL's discrete motion validator does, so a blocked motion is
  usually rejected after a few states. It samples: a pass is not a proof, which is why every path
  OMPL returns is re-checked by the independent checker before it counts.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from fibration_ros.core.scene import Circle, PolygonObstacle, Scene


@numba.njit(cache=True, inline="always")
def _point_segment_distance2(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    length2 = abx * abx + aby * aby
    t = ((px - ax) * abx + (py - ay) * aby) / length2 if length2 > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    dx, dy = ax + t * abx - px, ay + t * aby - py
    return dx * dx + dy * dy


@numba.njit(cache=True, inline="always")
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@numba.njit(cache=True)
def _segment_segment_distance2(ax, ay, bx, by, cx, cy, dx, dy):
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0  # proper crossing; touching and collinear cases come out of the distances below
    return min(min(_point_segment_distance2(ax, ay, cx, cy, dx, dy),
                   _point_segment_distance2(bx, by, cx, cy, dx, dy)),
               min(_point_segment_distance2(cx, cy, ax, ay, bx, by),
                   _point_segment_distance2(dx, dy, ax, ay, bx, by)))


@numba.njit(cache=True)
def _inside(px, py, edges, first, last):
    """Even-odd rule over all rings of one polygon: inside the shell and outside every hole."""
    inside = False
    for e in range(first, last):
        x0, y0, x1, y1 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        if (y0 > py) != (y1 > py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


@numba.njit(cache=True)
def _link_collides(ax, ay, bx, by, radius, centers, reach2, edges, ranges, boxes):
    for c in range(centers.shape[0]):
        if _point_segment_distance2(centers[c, 0], centers[c, 1], ax, ay, bx, by) <= reach2[c]:
            return True
    radius2 = radius * radius
    for p in range(ranges.shape[0]):
        # boxes are the polygon's bounds grown by the link radius: a segment outside cannot touch
        if (max(ax, bx) < boxes[p, 0] or min(ax, bx) > boxes[p, 2]
                or max(ay, by) < boxes[p, 1] or min(ay, by) > boxes[p, 3]):
            continue
        first, last = ranges[p, 0], ranges[p, 1]
        if _inside(ax, ay, edges, first, last) or _inside(bx, by, edges, first, last):
            return True
        for e in range(first, last):
            if _segment_segment_distance2(ax, ay, bx, by, edges[e, 0], edges[e, 1],
                                          edges[e, 2], edges[e, 3]) <= radius2:
                return True
    return False


@numba.njit(cache=True)
def _collides(q, lengths, radius, centers, reach2, edges, ranges, boxes):
    x = y = angle = 0.0
    for i in range(q.shape[0]):
        angle += q[i]
        nx, ny = x + lengths[i] * math.cos(angle), y + lengths[i] * math.sin(angle)
        if _link_collides(x, y, nx, ny, radius, centers, reach2, edges, ranges, boxes):
            return True
        x, y = nx, ny
    return False


@numba.njit(cache=True)
def _motion_free(q1, delta, count, lengths, radius, centers, reach2, edges, ranges, boxes):
    """States q1 + (i / count) delta for i = 1..count: the end first, then coarse to fine.

    Returns (free, states checked)."""
    q = q1 + delta
    checked = 1
    if _collides(q, lengths, radius, centers, reach2, edges, ranges, boxes):
        return False, checked
    top = 1
    while top * 2 <= count - 1:
        top *= 2
    stride = top
    while stride >= 1 and count > 1:
        for i in range(stride, count, stride):
            if stride != top and i % (2 * stride) == 0:
                continue  # visited at a coarser stride
            t = i / count
            for j in range(q1.shape[0]):
                q[j] = q1[j] + t * delta[j]
            checked += 1
            if _collides(q, lengths, radius, centers, reach2, edges, ranges, boxes):
                return False, checked
        stride //= 2
    return True, checked


class CompiledModel:
    """One scene's obstacles as flat arrays for the compiled predicate."""

    def __init__(self, scene: Scene):
        self.lengths = np.asarray(scene.arm.link_lengths, dtype=float)
        self.reach = np.cumsum(self.lengths[::-1])[::-1]  # R_i: chain length from joint i to the tip
        self.radius = float(scene.arm.link_radius)
        circles = [o for o in scene.obstacles if isinstance(o, Circle)]
        self.centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.reach2 = (np.array([c.radius for c in circles], dtype=float) + self.radius) ** 2
        edges, ranges, boxes = [], [], []
        for polygon in (o for o in scene.obstacles if isinstance(o, PolygonObstacle)):
            first = len(edges)
            for ring in (polygon.shell, *polygon.holes):
                ring = np.asarray(ring, dtype=float)
                edges += [(*ring[i], *ring[(i + 1) % len(ring)]) for i in range(len(ring))]
            ranges.append((first, len(edges)))
            shell = np.asarray(polygon.shell, dtype=float)
            boxes.append((*(shell.min(axis=0) - self.radius), *(shell.max(axis=0) + self.radius)))
        self.edges = np.array(edges, dtype=float).reshape(-1, 4)
        self.ranges = np.array(ranges, dtype=np.int64).reshape(-1, 2)
        self.boxes = np.array(boxes, dtype=float).reshape(-1, 4)
        self.states_checked = 0

    def _args(self):
        return (self.lengths, self.radius, self.centers, self.reach2, self.edges, self.ranges, self.boxes)

    def collides(self, q) -> bool:
        self.states_checked += 1
        return bool(_collides(np.asarray(q, dtype=float), *self._args()))

    def motion_free(self, q1, q2, step: float) -> bool:
        """Straight motion q1 -> q2 (q2 - q1 taken as given: the caller picks the winding)."""
        q1 = np.asarray(q1, dtype=float)
        delta = np.asarray(q2, dtype=float) - q1
        count = max(1, int(math.ceil(float(np.abs(delta) @ self.reach) / step)))
        free, checked = _motion_free(q1, delta, count, *self._args())
        self.states_checked += checked
        return bool(free)
