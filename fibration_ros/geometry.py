"""Exact, vectorized link-versus-obstacle geometry.

Two primitives serve every stage:
- ``ObstacleGeometry.segment_clearance``: distance from many segments to the obstacles (0 when
  they meet), for verifying configurations and motions exactly;
- ``ObstacleGeometry.blocked_orientations``: for many pivots and a link length, which of K
  sampled orientations make the link meet an obstacle. It computes the exact blocked arc of each
  (pivot, circle) and (pivot, polygon edge) pair and rasterizes the arcs, instead of testing
  pivots x orientations x edges (see shared/notes/performance.md).

Obstacles are compiled once per offset: ``grow`` > 0 inflates (thick links), < 0 erodes (the
Lipschitz margin of conservative cells). Circles are offset exactly; polygons through shapely's
buffer, corrected so the approximation is never larger than the true offset set, which is the
safe direction for certificates (they only ever claim "blocked" for points inside obstacles).
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.spatial import cKDTree

from .scene import Circle, Obstacle

QUAD_SEGS = 8
# Chords of a buffered arc lie within cos(half the chord angle) of the arc's radius.
_CHORD_FACTOR = math.cos(math.pi / (4 * QUAD_SEGS))
TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    return (np.asarray(angle) + math.pi) % TWO_PI - math.pi


def _point_segment_distance_xy(px, py, ax, ay, bx, by):
    # componentwise: this is the innermost loop of every clearance evaluation
    abx, aby = bx - ax, by - ay
    denom = abx * abx + aby * aby
    t = ((px - ax) * abx + (py - ay) * aby) / np.where(denom > 0, denom, 1.0)
    t = np.clip(t, 0.0, 1.0)
    dx, dy = px - ax - t * abx, py - ay - t * aby
    return np.sqrt(dx * dx + dy * dy)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return _point_segment_distance_xy(p[..., 0], p[..., 1], a[..., 0], a[..., 1], b[..., 0], b[..., 1])


def segment_segment_distance(a, b, c, d) -> np.ndarray:
    """Distance between segments ab and cd (broadcast); 0 when they cross."""
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    cx, cy, dx, dy = c[..., 0], c[..., 1], d[..., 0], d[..., 1]
    d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    nearest = np.minimum(
        np.minimum(_point_segment_distance_xy(ax, ay, cx, cy, dx, dy),
                   _point_segment_distance_xy(bx, by, cx, cy, dx, dy)),
        np.minimum(_point_segment_distance_xy(cx, cy, ax, ay, bx, by),
                   _point_segment_distance_xy(dx, dy, ax, ay, bx, by)))
    return np.where(crossing, 0.0, nearest)


class ObstacleGeometry:
    """Obstacles offset by ``grow`` and compiled into arrays of circles and polygon edges."""

    def __init__(self, obstacles: tuple[Obstacle, ...], grow: float = 0.0):
        self.grow = grow
        circles = [o for o in obstacles if isinstance(o, Circle) and o.radius + grow > 0]
        self.circle_centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.circle_radii = np.array([c.radius + grow for c in circles], dtype=float)
        # Negative buffers approximate concave arcs by chords that lie too close; buffer further.
        offset = grow if grow >= 0 else grow / _CHORD_FACTOR
        polygons = []
        for obstacle in obstacles:
            if isinstance(obstacle, Circle):
                continue
            shape = obstacle.geometry()
            if offset != 0:
                shape = shape.buffer(offset, quad_segs=QUAD_SEGS)
            polygons.extend(p for p in getattr(shape, "geoms", [shape]) if not p.is_empty)
        self.polygons = polygons
        edges, owner = [], []
        for index, polygon in enumerate(polygons):
            for ring in [polygon.exterior, *polygon.interiors]:
                xy = np.asarray(ring.coords)
                edges.append(np.hstack([xy[:-1], xy[1:]]))
                owner.append(np.full(len(xy) - 1, index))
        self.edges = np.vstack(edges) if edges else np.zeros((0, 4))
        self.edge_owner = np.concatenate(owner) if owner else np.zeros(0, dtype=int)
        # bounding circles: a cheap lower bound on the distance to each polygon
        self.bound_centers = np.array([np.asarray(p.exterior.coords).mean(axis=0) for p in polygons]).reshape(-1, 2)
        self.bound_radii = np.array([np.linalg.norm(np.asarray(p.exterior.coords) - c, axis=1).max()
                                     for p, c in zip(polygons, self.bound_centers)])
        for polygon in polygons:
            shapely.prepare(polygon)

    @property
    def empty(self) -> bool:
        return len(self.circle_radii) == 0 and len(self.polygons) == 0

    def points_inside(self, points: np.ndarray) -> np.ndarray:
        """Which points lie in the closed obstacle set."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        inside = np.zeros(len(points), dtype=bool)
        if len(self.circle_radii):
            distance = np.linalg.norm(points[:, None, :] - self.circle_centers[None], axis=-1)
            inside |= (distance <= self.circle_radii).any(axis=1)
        for polygon in self.polygons:
            inside |= shapely.intersects_xy(polygon, points[:, 0], points[:, 1])
        return inside

    def segment_clearance(self, a: np.ndarray, b: np.ndarray, exact_within: float = math.inf) -> np.ndarray:
        """Distance from each segment a[i]-b[i] to the obstacle set (0 when they meet).

        Beyond ``exact_within`` of a polygon's bounding circle the distance to that circle is
        returned instead: a lower bound, which is all a clearance certificate needs.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        clearance = np.full(len(a), np.inf)
        if len(self.circle_radii):
            distance = point_segment_distance(self.circle_centers[None], a[:, None], b[:, None])
            clearance = np.minimum(clearance, (distance - self.circle_radii).min(axis=1))
        for index, polygon in enumerate(self.polygons):
            bound = point_segment_distance(self.bound_centers[index], a, b) - self.bound_radii[index]
            near = np.nonzero(bound <= exact_within)[0]
            far = np.ones(len(a), dtype=bool)
            far[near] = False
            clearance[far] = np.minimum(clearance[far], bound[far])
            if not len(near):
                continue
            edges = self.edges[self.edge_owner == index]
            distance = segment_segment_distance(a[near, None], b[near, None], edges[None, :, :2],
                                                edges[None, :, 2:]).min(axis=1)
            # a segment with no boundary crossing is inside the polygon iff an endpoint is
            inside = shapely.intersects_xy(polygon, a[near, 0], a[near, 1])
            clearance[near] = np.minimum(clearance[near], np.where(inside, 0.0, distance))
        return np.maximum(clearance, 0.0)

    def blocked_orientations(self, pivots: np.ndarray, length: float, samples: int,
                             phase: float | None = None, arc_margin: float = 0.0) -> np.ndarray:
        """(P, K) bool: the link pivot[p] -> pivot[p] + length * (cos, sin)(phi_k) meets an obstacle.

        phi_k = phase + k * 2 pi / K (default phase: -pi + half a step, the cell centres).
        ``arc_margin`` > 0 shrinks every blocked arc (fewer samples blocked: the certificate side),
        < 0 grows it.
        """
        pivots = np.asarray(pivots, dtype=float).reshape(-1, 2)
        step = TWO_PI / samples
        phase = -math.pi + 0.5 * step if phase is None else phase
        full = np.zeros(len(pivots), dtype=bool)
        owners, centres, halves = [], [], []

        if len(self.circle_radii):
            delta = self.circle_centers[None] - pivots[:, None]
            distance = np.linalg.norm(delta, axis=-1)
            radius = np.broadcast_to(self.circle_radii, distance.shape)
            full |= (distance <= radius).any(axis=1)
            near = (distance > radius) & (distance - radius <= length)
            p, c = np.nonzero(near)
            d, r = distance[p, c], radius[p, c]
            tangent_reached = length * length >= d * d - r * r
            half = np.where(tangent_reached, np.arcsin(np.clip(r / d, -1, 1)),
                            np.arccos(np.clip((length ** 2 + d * d - r * r) / (2 * length * d), -1, 1)))
            owners.append(p)
            centres.append(np.arctan2(delta[p, c, 1], delta[p, c, 0]))
            halves.append(half)

        if len(self.edges):
            for polygon in self.polygons:
                full |= shapely.intersects_xy(polygon, pivots[:, 0], pivots[:, 1])
            p, e = self._pivot_edge_pairs(pivots, length)
            if len(p):
                start, end = self.edges[e, :2], self.edges[e, 2:]
                rel = start - pivots[p]
                direction = end - start
                qa = np.einsum("ij,ij->i", direction, direction)
                qb = 2 * np.einsum("ij,ij->i", rel, direction)
                qc = np.einsum("ij,ij->i", rel, rel) - length * length
                disc = qb * qb - 4 * qa * qc
                ok = disc >= 0
                root = np.sqrt(np.where(ok, disc, 0.0))
                s_lo = np.maximum(0.0, (-qb - root) / (2 * qa))
                s_hi = np.minimum(1.0, (-qb + root) / (2 * qa))
                ok &= s_lo <= s_hi
                p, rel, direction, s_lo, s_hi = p[ok], rel[ok], direction[ok], s_lo[ok], s_hi[ok]
                first = rel + s_lo[:, None] * direction
                second = rel + s_hi[:, None] * direction
                angle_first = np.arctan2(first[:, 1], first[:, 0])
                span = wrap_angle(np.arctan2(second[:, 1], second[:, 0]) - angle_first)
                owners.append(p)
                centres.append(angle_first + 0.5 * span)
                halves.append(0.5 * np.abs(span))

        blocked = np.zeros((len(pivots), samples), dtype=bool)
        if owners:
            blocked = _rasterize_arcs(np.concatenate(owners), np.concatenate(centres),
                                      np.concatenate(halves) - arc_margin, len(pivots), samples,
                                      phase, step)
        blocked[full] = True
        return blocked

    def _pivot_edge_pairs(self, pivots: np.ndarray, length: float):
        """Candidate (pivot, edge) pairs: pivots within reach of an edge (a k-d tree query)."""
        middle = 0.5 * (self.edges[:, :2] + self.edges[:, 2:])
        half_length = 0.5 * np.linalg.norm(self.edges[:, 2:] - self.edges[:, :2], axis=1)
        tree = cKDTree(pivots)
        owners, edges = [], []
        for radius in np.unique(np.round(half_length, 3)):
            # group edges of similar length so one vectorized query serves each group
            group = np.nonzero(np.round(half_length, 3) == radius)[0]
            hits = tree.query_ball_point(middle[group], r=length + radius + 1e-3)
            counts = np.fromiter((len(h) for h in hits), dtype=int, count=len(hits))
            if counts.sum():
                owners.append(np.concatenate([np.asarray(h, dtype=int) for h in hits if h]))
                edges.append(np.repeat(group, counts))
        if not owners:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        return np.concatenate(owners), np.concatenate(edges)


def _rasterize_arcs(owners, centres, halves, rows, samples, phase, step) -> np.ndarray:
    """Mark samples phi_k = phase + k step lying in the closed arcs [centre - half, centre + half]."""
    keep = halves >= 0
    owners, centres, halves = owners[keep], centres[keep], halves[keep]
    first = np.ceil((centres - halves - phase) / step).astype(np.int64)
    last = np.floor((centres + halves - phase) / step).astype(np.int64)
    count = last - first + 1
    blocked = np.zeros((rows, samples), dtype=bool)
    whole = count >= samples
    blocked[owners[whole]] = True
    some = (count > 0) & ~whole
    owners, first, count = owners[some], first[some] % samples, count[some]
    # Difference array over a doubled circle handles arcs that wrap past k = K - 1; only rows
    # that own an arc take part, laid out (K, rows) so the cumulative sum runs over contiguous rows.
    rows_with_arcs, row = np.unique(owners, return_inverse=True)
    marks = np.zeros((2 * samples + 1, len(rows_with_arcs)), dtype=np.int16)
    np.add.at(marks, (first, row), 1)
    np.add.at(marks, (first + count, row), -1)
    covered = np.cumsum(marks, axis=0, dtype=np.int16)[:2 * samples] > 0
    blocked[rows_with_arcs] |= (covered[:samples] | covered[samples:]).T
    return blocked
