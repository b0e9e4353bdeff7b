"""A polygon's edges indexed for nearness: which edges can lie within a distance of a segment or
a point, so the exact tests run on those pairs alone.

A dense outline has thousands of edges, and testing every link against every edge made a
trajectory's verification cost seconds and a gigabyte (a 2R arm in a 1,104-vertex hole). The
edges' bounding boxes go into shapely's STRtree, the vertices into a k-d tree: a query point's
nearest vertex bounds its distance to the boundary from above, and every edge within a distance
r of a segment has its box within r of the segment's box, so the tree's box query returns a
superset of the pairs that matter (never fewer: the exact tests then decide). Of those, an edge
whose midpoint lies farther from the segment than half its length beyond the nearest midpoint
cannot be the nearest edge, and is left out before the exact tests.
"""
from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

# relative and absolute widening of a query's reach, so that the float boxes and distances can
# only return more candidate pairs, never fewer
_REACH_SLACK = 1e-9
_TINY = 1e-12


class EdgeIndex:
    """The (E, 4) edges ``x0, y0, x1, y1`` of one polygon (every ring), indexed."""

    def __init__(self, edges: np.ndarray):
        self.edges = np.asarray(edges, dtype=float).reshape(-1, 4)
        boxes = shapely.box(np.minimum(self.edges[:, 0], self.edges[:, 2]), np.minimum(self.edges[:, 1], self.edges[:, 3]),
                            np.maximum(self.edges[:, 0], self.edges[:, 2]), np.maximum(self.edges[:, 1], self.edges[:, 3]))
        self._tree = shapely.STRtree(boxes)
        self._vertices = cKDTree(self.edges[:, :2])
        # each edge's midpoint and half its length (rounded up): every point of the edge lies
        # within that of the midpoint
        self.middles = 0.5 * (self.edges[:, :2] + self.edges[:, 2:])
        self.halves = 0.5 * np.hypot(*(self.edges[:, 2:] - self.edges[:, :2]).T) * (1 + _REACH_SLACK) + _TINY

    def upper_distance(self, points: np.ndarray, beyond: float = np.inf) -> np.ndarray:
        """(P,) at least the distance from each point to the polygon's boundary: to its nearest
        vertex, a point of the boundary (rounded up); inf where no vertex is within ``beyond``
        (the k-d tree stops looking there)."""
        distance, _ = self._vertices.query(np.asarray(points, dtype=float).reshape(-1, 2), distance_upper_bound=beyond)
        return distance * (1 + _REACH_SLACK) + _TINY

    def pairs_near(self, low: np.ndarray, high: np.ndarray, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(query, edge) index pairs: every edge that comes within ``reach[i]`` of the box
        ``low[i]``-``high[i]`` (a segment's or a point's), and maybe some more."""
        reach = np.asarray(reach, dtype=float) * (1 + _REACH_SLACK) + _TINY
        low = np.asarray(low, dtype=float) - reach[:, None]
        high = np.asarray(high, dtype=float) + reach[:, None]
        query, edge = self._tree.query(shapely.box(low[:, 0], low[:, 1], high[:, 0], high[:, 1]))
        return query.astype(np.int64), edge.astype(np.int64)
