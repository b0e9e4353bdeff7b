"""The search's collision checker: the same exact clearances as ``verify.ArmChecker`` in fewer,
larger numpy operations.

The search evaluates many small batches (a bisection round, a batch of extensions), where
``ObstacleGeometry.segment_clearance``'s loop over polygons costs more in per-call overhead than
in arithmetic. Here every polygon edge is one column of one (segments x edges) distance array,
reduced per polygon, and the inside test is an even-odd crossing count over the same columns
(a point on a boundary has distance 0 to it, so how the count treats it does not matter).
Distances are exact; the count's x-intercept is floating point, so a point within ~1e-12 m of
a long edge can land on the wrong side (the adversary's round 3: a free start called inside).
So only the search uses it, where either error costs time, never soundness: every returned
trajectory is verified by ``verify_trajectory`` with the reference checker, and the planner's
certificates use the reference checker too. Large batches go to the reference path.
"""
from __future__ import annotations

import math

import numpy as np

from .geometry import point_segment_distance, segment_segment_distance
from .kinematics import joint_positions
from .scene import Scene
from .verify import ArmChecker


# above this many (segment, edge) pairs the reference path, which skips polygons far away, wins
# (measured: constricted_10 with 4 configurations 2.0 -> 0.7 ms, paper_5r 1024: 2.6 vs 15.7 ms)
MAX_PAIRS = 6000


class SearchChecker(ArmChecker):
    """``exact_within``: beyond it large batches may get lower bounds (as in ``ArmChecker``)."""

    def __init__(self, scene: Scene, safety_margin: float = 0.0, exact_within: float = math.inf):
        super().__init__(scene, safety_margin, exact_within)
        geometry = self.obstacles
        self._edges = geometry.edges                      # grouped by polygon, in order
        owner = geometry.edge_owner
        self._starts = np.nonzero(np.r_[True, owner[1:] != owner[:-1]])[0] if len(owner) else np.zeros(0, int)
        x1, y1, x2, y2 = (self._edges[:, k] for k in range(4))
        dy = y2 - y1
        self._edge_x1, self._edge_y1, self._edge_y2 = x1, y1, y2
        # x where the edge's line meets a horizontal ray: x1 + (py - y1) * slope
        self._slope = np.where(dy != 0, (x2 - x1) / np.where(dy != 0, dy, 1.0), 0.0)

    def link_clearances(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1, len(self.lengths))
        if q.size * len(self._edges) > MAX_PAIRS:
            return super().link_clearances(q)
        points = joint_positions(self.lengths, q)
        a = points[:, :-1].reshape(-1, 2)
        b = points[:, 1:].reshape(-1, 2)
        self.link_checks += len(a)
        if self.obstacles.empty:
            return np.full(q.shape, self.far_clearance - self.radius)
        clearance = np.full(len(a), self.far_clearance)
        geometry = self.obstacles
        if len(geometry.circle_radii):
            distance = point_segment_distance(geometry.circle_centers[None], a[:, None], b[:, None])
            clearance = np.minimum(clearance, (distance - geometry.circle_radii).min(axis=1))
        if len(self._edges):
            edges = self._edges
            distance = segment_segment_distance(a[:, None], b[:, None], edges[None, :, :2], edges[None, :, 2:])
            px, py = a[:, 0:1], a[:, 1:2]
            crosses = ((self._edge_y1 > py) != (self._edge_y2 > py)) & (
                px < self._edge_x1 + (py - self._edge_y1) * self._slope)
            inside = np.add.reduceat(crosses, self._starts, axis=1) % 2 == 1
            per_polygon = np.minimum.reduceat(distance, self._starts, axis=1)
            clearance = np.minimum(clearance, np.where(inside, 0.0, per_polygon).min(axis=1))
        return np.maximum(clearance, 0.0).reshape(q.shape) - self.radius
