"""Exact, vectorized link-versus-obstacle geometry.

Two primitives serve every stage:
- ``ObstacleGeometry.segment_clearance``: distance from many segments to the obstacles (0 when
  they meet), for verifying configurations and motions exactly;
- ``ObstacleGeometry.blocked_orientations``: for many pivots and a link length, which of K
  sampled orientations make the link meet an obstacle. It computes the exact blocked arc of each
  (pivot, disk) and (pivot, edge) pair and rasterizes the arcs, instead of testing
  pivots x orientations x edges (see shared/notes/performance.md).

Obstacles are compiled once per offset ``grow``. For grow >= 0 (thick links) nothing is
approximated: a polygon grown by r is kept as the polygon and r, a point or segment meets it iff
its exact distance to the polygon is <= r, and its blocked arcs are those of the outward edges
shifted by r and of the disks of radius r at the convex corners (together they hold the grown
set's whole boundary). For grow < 0 (the Lipschitz margin of conservative cells) the eroded
polygon is shapely's negative buffer, checked exactly against the original (``_eroded``), so it
lies inside the true erosion. Certificates only ever claim "blocked" for points inside obstacles,
so an inner approximation is their safe side.

Predicates treat touching and collinear cases as contact and are exact for the given coordinates
(orientation signs in floating point where Shewchuk's error bound allows, rational arithmetic
otherwise); a segment that meets no edge is inside a polygon iff an endpoint or its midpoint is.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import shapely
from scipy.spatial import cKDTree
from shapely.geometry.polygon import orient

from fibration_ros.core.edge_index import EdgeIndex
from fibration_ros.core.kinematics import wrap_angle
from fibration_ros.core.scene import Circle, Obstacle
from fibration_ros.core.termination import Terminated, TerminationCondition, never

QUAD_SEGS = 8
# GEOS fillets a turn of angle a with round(a / quantum) chords (quantum = pi / (2 QUAD_SEGS)), so
# one chord spans up to 1.5 quanta and its middle lies cos(0.75 quantum) of the radius from the
# corner. Only the first guess of the erosion distance uses this; ``_eroded`` checks the result.
_FILLET_CHORD_FACTOR = math.cos(0.75 * math.pi / (2 * QUAD_SEGS))
# blocked_orientations with arc_margin > 0 answers for obstacles offset by this much less and
# links this much shorter (m): fewer blocked samples, the certificates' safe side. The arc
# formulas are ill-conditioned in angle near tangency, but their arc ends are points near the
# true contact: a disk's within a few roundoffs of the link's length, an edge's within a few
# roundoffs of the coordinates (its quadratic is solved about the foot of the perpendicular,
# ``_edge_arcs``): under 1e-11 m for coordinates within scene.MAX_COORDINATE (1e4 m), which
# this margin covers. (Solved about the edge's start, the rounding of |start - pivot|^2 moved
# the tangency of an edge reaching 1e4 m away by 5-7e-8 m.)
GEOMETRIC_MARGIN = 1e-9
# Shewchuk's bound on the rounding of a 2x2 orientation determinant (ccwerrboundA): a computed
# value larger than this times the sum of the products' magnitudes has the right sign.
_ORIENTATION_ERROR = (3.0 + 16.0 * 2.0 ** -53) * 2.0 ** -53
_EROSION_ATTEMPTS = 4
# a polygon of more vertices is simplified to at most this many before its erosion, first within
# this share of the depth, the tolerance doubled (at most _SIMPLIFY_DOUBLINGS times) until it fits
_SIMPLIFY_ABOVE = 256
_SIMPLIFY_SHARE = 0.1
_SIMPLIFY_DOUBLINGS = 16
TWO_PI = 2.0 * math.pi
_SMALLEST_POSITIVE = np.finfo(float).tiny
# points along a segment whose nearest vertices bound its distance to a polygon from above
_UPPER_SAMPLES = 3
# a float point-segment distance lies within 16 units of roundoff of the coordinates' magnitude
DISTANCE_ROUNDING = 16 * 2.0 ** -53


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


def _orientation(px, py, qx, qy, rx, ry) -> np.ndarray:
    """Exact sign of (p - r) x (q - r) for the given doubles: +1 when p, q, r turn left, -1
    right, 0 collinear. Floating point decides where Shewchuk's error bound allows; the rare
    near-degenerate cases are redone in exact rational arithmetic."""
    left = (px - rx) * (qy - ry)
    right = (py - ry) * (qx - rx)
    det = left - right
    bound = _ORIENTATION_ERROR * (np.abs(left) + np.abs(right))
    sign = np.sign(det)
    # bound 0: both products are exactly 0 (a factor is), so det = 0 is exact
    unsure = (np.abs(det) <= bound) & (bound > 0)
    if unsure.any():
        if np.ndim(sign) == 0:
            return float(_exact_orientation(*(float(v) for v in (px, py, qx, qy, rx, ry))))
        where = np.nonzero(unsure)
        values = [np.broadcast_to(v, sign.shape)[where].tolist() for v in (px, py, qx, qy, rx, ry)]
        sign[where] = [_exact_orientation(*v) for v in zip(*values)]
    return sign


def _exact_orientation(px, py, qx, qy, rx, ry) -> int:
    px, py, qx, qy, rx, ry = map(Fraction, (px, py, qx, qy, rx, ry))
    det = (px - rx) * (qy - ry) - (py - ry) * (qx - rx)
    return (det > 0) - (det < 0)


def _segments_touch(ax, ay, bx, by, cx, cy, dx, dy) -> np.ndarray:
    """Segments ab and cd share a point (crossing, touching, or overlapping collinearly): the
    textbook test with exact signs, so it is exact for the given coordinates."""
    s1 = _orientation(cx, cy, dx, dy, ax, ay)
    s2 = _orientation(cx, cy, dx, dy, bx, by)
    s3 = _orientation(ax, ay, bx, by, cx, cy)
    s4 = _orientation(ax, ay, bx, by, dx, dy)

    def in_box(px, py, qx, qy, rx, ry):   # a point on a segment's line is on it iff in its box
        return ((np.minimum(qx, rx) <= px) & (px <= np.maximum(qx, rx))
                & (np.minimum(qy, ry) <= py) & (py <= np.maximum(qy, ry)))

    return (((s1 * s2 < 0) & (s3 * s4 < 0))
            | ((s1 == 0) & in_box(ax, ay, cx, cy, dx, dy)) | ((s2 == 0) & in_box(bx, by, cx, cy, dx, dy))
            | ((s3 == 0) & in_box(cx, cy, ax, ay, bx, by)) | ((s4 == 0) & in_box(dx, dy, ax, ay, bx, by)))


def segment_segment_distance(a, b, c, d) -> np.ndarray:
    """Distance between segments ab and cd (broadcast); exactly 0 when they touch."""
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    cx, cy, dx, dy = c[..., 0], c[..., 1], d[..., 0], d[..., 1]
    nearest = np.minimum(
        np.minimum(_point_segment_distance_xy(ax, ay, cx, cy, dx, dy),
                   _point_segment_distance_xy(bx, by, cx, cy, dx, dy)),
        np.minimum(_point_segment_distance_xy(cx, cy, ax, ay, bx, by),
                   _point_segment_distance_xy(dx, dy, ax, ay, bx, by)))
    return np.where(_segments_touch_where_boxes_meet(ax, ay, bx, by, cx, cy, dx, dy), 0.0, nearest)


def _segments_touch_where_boxes_meet(ax, ay, bx, by, cx, cy, dx, dy) -> np.ndarray:
    """``_segments_touch`` (broadcast), its exact orientation tests run only on the pairs whose
    bounding boxes overlap (exact comparisons; segments share a point only then): the same
    answer, and a trajectory check's links mostly have no edge in their box."""
    values = np.broadcast_arrays(ax, ay, bx, by, cx, cy, dx, dy)
    shape = values[0].shape
    ax, ay, bx, by, cx, cy, dx, dy = flat = [np.ravel(v) for v in values]   # 0-d inputs too
    pairs = np.nonzero((np.minimum(ax, bx) <= np.maximum(cx, dx)) & (np.minimum(cx, dx) <= np.maximum(ax, bx))
                       & (np.minimum(ay, by) <= np.maximum(cy, dy)) & (np.minimum(cy, dy) <= np.maximum(ay, by)))[0]
    touching = np.zeros(len(ax), dtype=bool)
    if len(pairs):
        touching[pairs] = _segments_touch(*(v[pairs] for v in flat))
    return touching.reshape(shape)


def _simplified(polygon, tolerance: float):
    """(the polygon with at most _SIMPLIFY_ABOVE vertices, the tolerance that took): Douglas-
    Peucker with ``tolerance``, doubled until it is small enough; itself when it already is."""
    def vertices(shape) -> int:
        return int(shapely.get_num_coordinates(shape))
    if vertices(polygon) <= _SIMPLIFY_ABOVE:
        return polygon, 0.0
    simple = polygon.simplify(tolerance, preserve_topology=True)
    for _ in range(_SIMPLIFY_DOUBLINGS):
        if vertices(simple) <= _SIMPLIFY_ABOVE:
            break
        tolerance *= 2.0
        simple = polygon.simplify(tolerance, preserve_topology=True)
    return simple, tolerance


def _eroded(polygon, depth: float) -> list:
    """Polygons inside ``polygon`` whose every point lies at least ``depth`` deep in it.

    shapely's negative buffer is only a candidate (its fillet chords and input simplification
    are approximations); it is kept once checked exactly: the shallowest point of a region lies on
    its boundary (depth has no interior minimum), so the boundaries' distance is the least depth.
    """
    # A dense outline is simplified first, to at most _SIMPLIFY_ABOVE vertices, and eroded by as
    # much more as the simplification may have moved it: GEOS's buffer of a noisy 4096-point
    # outline took 0.3-0.9 s, of its simplification milliseconds. The candidate is still checked
    # against the polygon itself below, so the simplification costs depth (a weaker inner set) or
    # a further attempt, never soundness.
    source, moved = _simplified(polygon, _SIMPLIFY_SHARE * depth)
    distance = depth / _FILLET_CHORD_FACTOR + moved
    for _ in range(_EROSION_ATTEMPTS):
        shape = source.buffer(-distance, quad_segs=QUAD_SEGS)
        if shape.is_empty:
            return []
        # GEOS's linework distance rounds at ~1e-16 m (0 when near-touching): far below the
        # GEOMETRIC_MARGIN the callers add to ``depth``
        shallowest = float(shapely.distance(shape.boundary, polygon.boundary))
        if shallowest >= depth and polygon.contains(shape):
            return [p for p in getattr(shape, "geoms", [shape]) if not p.is_empty]
        distance += 1.01 * max(depth - shallowest, 0.0) + 1e-12
    return []  # not proved deep enough: an empty erosion claims nothing (the safe side)


class _PolygonSet:
    """Polygons, each taken with every point within ``radius`` >= 0 of it, as edge arrays."""

    def __init__(self, polygons, radius: float):
        self.radius = radius
        self.polygons = [orient(p, 1.0) for p in polygons]   # exterior CCW, holes CW: inside on the left
        edges, owner, corners = [], [], []
        for index, polygon in enumerate(self.polygons):
            shapely.prepare(polygon)
            for ring in [polygon.exterior, *polygon.interiors]:
                xy = np.asarray(ring.coords)[:-1]
                xy = xy[np.any(xy != np.roll(xy, -1, axis=0), axis=1)]   # no zero-length edges
                following = np.roll(xy, -1, axis=0)
                edges.append(np.hstack([xy, following]))
                owner.append(np.full(len(xy), index))
                into, out = xy - np.roll(xy, 1, axis=0), following - xy
                # left turns are the convex corners; omitting one would only drop blocked arcs
                corners.append(xy[into[:, 0] * out[:, 1] - into[:, 1] * out[:, 0] > 0])
        self.edges = np.vstack(edges) if edges else np.zeros((0, 4))
        self.edge_owner = np.concatenate(owner) if owner else np.zeros(0, dtype=int)
        self.edges_of = [self.edges[self.edge_owner == i] for i in range(len(self.polygons))]
        self._edge_indices: list[EdgeIndex | None] = [None] * len(self.polygons)
        self._outer_tree = self._corner_tree = None   # built when blocked arcs first need them
        self.edge_scale = np.array([np.abs(e).max(initial=0.0) for e in self.edges_of])
        self.corners = np.vstack(corners) if corners else np.zeros((0, 2))
        direction = self.edges[:, 2:] - self.edges[:, :2]
        length = np.linalg.norm(direction, axis=1, keepdims=True)
        # outward normals (right of the direction); the grown set's boundary lies on these sides
        normal = np.stack([direction[:, 1], -direction[:, 0]], axis=1) / np.where(length > 0, length, 1.0)
        self.outer_edges = self.edges + radius * np.hstack([normal, normal])
        self.boxes = np.array([p.bounds for p in self.polygons]).reshape(-1, 4)
        # bounding circles: a cheap lower bound on the distance to each polygon (radius inflated
        # by a rounding margin so the bound never exceeds the true distance)
        self.bound_centers = 0.5 * (self.boxes[:, :2] + self.boxes[:, 2:])
        self.bound_radii = np.array([np.linalg.norm(np.asarray(p.exterior.coords) - c, axis=1).max()
                                     for p, c in zip(self.polygons, self.bound_centers)]) * (1 + 1e-12) + 1e-12

    def outer_edges_near(self, pivots: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(pivot, outer edge) pairs whose edge's box comes within ``reach`` of the pivot (every
        edge with a point that near is among them): an STRtree of the edges' boxes, queried with
        the pivots, so a few pivots among many edges cost what their neighbourhood costs."""
        if self._outer_tree is None:
            e = self.outer_edges
            self._outer_tree = shapely.STRtree(shapely.box(np.minimum(e[:, 0], e[:, 2]), np.minimum(e[:, 1], e[:, 3]),
                                                           np.maximum(e[:, 0], e[:, 2]), np.maximum(e[:, 1], e[:, 3])))
        x, y = pivots[:, 0], pivots[:, 1]
        p, e = self._outer_tree.query(shapely.box(x - reach, y - reach, x + reach, y + reach))
        return p.astype(np.int64), e.astype(np.int64)

    def corners_near(self, pivots: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(pivot, convex corner) pairs within ``reach`` of each other (a k-d tree of the corners)."""
        if self._corner_tree is None:
            self._corner_tree = cKDTree(self.corners)
        return _flatten_hits(self._corner_tree.query_ball_point(pivots, r=reach))

    def edge_index(self, index: int) -> EdgeIndex:
        """Polygon ``index``'s edges indexed for nearness, built when first asked."""
        if self._edge_indices[index] is None:
            self._edge_indices[index] = EdgeIndex(self.edges_of[index])
        return self._edge_indices[index]

    def distance_to_points(self, index: int, points: np.ndarray, within: float) -> np.ndarray:
        """(P,) exact distance from points to polygon ``index`` (0 inside) where it is at most
        ``within``; the others get inf. Only the edges the index finds within ``within`` of a
        point are measured (every edge that near is among them)."""
        x0, y0, x1, y1 = self.boxes[index]
        near = np.nonzero((points[:, 0] >= x0 - within) & (points[:, 0] <= x1 + within)
                          & (points[:, 1] >= y0 - within) & (points[:, 1] <= y1 + within))[0]
        distance = np.full(len(points), np.inf)
        if not len(near):
            return distance
        inside = shapely.intersects_xy(self.polygons[index], points[near, 0], points[near, 1])
        xy = points[near]
        point, edge = self.edge_index(index).pairs_near(xy, xy, np.full(len(near), within))
        edges = self.edges_of[index][edge]
        measured = np.full(len(near), np.inf)
        np.minimum.at(measured, point, _point_segment_distance_xy(xy[point, 0], xy[point, 1], edges[:, 0], edges[:, 1],
                                                                  edges[:, 2], edges[:, 3]))
        distance[near] = np.where(inside, 0.0, np.where(measured <= within, measured, np.inf))
        return distance

    def contains_points(self, points: np.ndarray) -> np.ndarray:
        """Which points lie in some polygon grown by the radius (exact distance <= radius)."""
        inside = np.zeros(len(points), dtype=bool)
        for index, polygon in enumerate(self.polygons):
            if self.radius == 0:
                inside |= shapely.intersects_xy(polygon, points[:, 0], points[:, 1])
            else:
                inside |= self.distance_to_points(index, points, self.radius) <= self.radius
        return inside

    def segment_distance(self, index: int, a: np.ndarray, b: np.ndarray, beyond: float = math.inf) -> np.ndarray:
        """Exact distance from segments a-b to polygon ``index``, 0 when they meet; a segment
        farther than ``beyond`` gets ``beyond`` or more, a lower bound. Only the edges within
        reach of each segment are tested (``EdgeIndex``: every edge nearer than its nearest
        vertex, or than ``beyond``, is among them), so a dense outline costs what its nearby
        edges cost."""
        index_ = self.edge_index(index)
        # the distance from any point of a segment bounds the segment's from above: the least
        # over points along it keeps the box query to the edges near the segment's nearest part
        along = np.linspace(0.0, 1.0, _UPPER_SAMPLES)[:, None, None]
        upper = index_.upper_distance((a + along * (b - a)).reshape(-1, 2), beyond).reshape(_UPPER_SAMPLES, -1).min(axis=0)
        reach = np.minimum(upper, beyond)
        segment, edge = index_.pairs_near(np.minimum(a, b), np.maximum(a, b), reach)
        # an edge whose midpoint is farther than half its length beyond the nearest midpoint (a
        # point of the boundary: an upper bound) cannot be nearest, nor touch: left out
        middle = _point_segment_distance_xy(*index_.middles[edge].T, a[segment, 0], a[segment, 1],
                                            b[segment, 0], b[segment, 1])
        nearest_middle = reach.copy()
        np.minimum.at(nearest_middle, segment, middle * (1 + 1e-9) + 1e-12)
        keep = middle - index_.halves[edge] <= nearest_middle[segment]
        segment, edge = segment[keep], edge[keep]
        edges = self.edges_of[index][edge]
        ax, ay, bx, by = a[segment, 0], a[segment, 1], b[segment, 0], b[segment, 1]
        cx, cy, dx, dy = edges[:, 0], edges[:, 1], edges[:, 2], edges[:, 3]
        touching = np.zeros(len(a), dtype=bool)
        touching[segment[_segments_touch_where_boxes_meet(ax, ay, bx, by, cx, cy, dx, dy)]] = True
        # an edge nearer than the reach is a candidate; when none is, the distance is at least it
        nearest = reach.copy()
        np.minimum.at(nearest, segment, np.minimum(
            np.minimum(_point_segment_distance_xy(ax, ay, cx, cy, dx, dy),
                       _point_segment_distance_xy(bx, by, cx, cy, dx, dy)),
            np.minimum(_point_segment_distance_xy(cx, cy, ax, ay, bx, by),
                       _point_segment_distance_xy(dx, dy, ax, ay, bx, by))))
        # a segment meeting no edge lies wholly inside or outside: both an endpoint and the
        # midpoint must be outside for it to count as outside
        polygon = self.polygons[index]
        middle = 0.5 * (a + b)
        inside = (shapely.intersects_xy(polygon, a[:, 0], a[:, 1])
                  | shapely.intersects_xy(polygon, middle[:, 0], middle[:, 1]))
        # meeting no edge and not inside by the exact tests: free, though the float distance
        # can round to 0 at 1e4 m coordinates (a start 1-2.5e-12 m from a long edge): the
        # smallest positive value keeps it free, and certifies no motion
        return np.where(touching | inside, 0.0, np.maximum(nearest, _SMALLEST_POSITIVE))


class ObstacleGeometry:
    """Obstacles offset by ``grow`` and compiled into arrays of circles and polygon edges.

    For grow >= 0 every method is exact for the obstacles grown by ``grow``. For grow < 0 the
    compiled set lies inside the true erosion by a further GEOMETRIC_MARGIN: ``points_inside`` and
    ``blocked_orientations`` may miss points near its boundary (the certificates' safe side), and
    ``segment_clearance`` measures to that inner set.
    """

    def __init__(self, obstacles: tuple[Obstacle, ...], grow: float = 0.0, stop: TerminationCondition = never):
        self.grow = grow
        self._stop = stop   # asked between the polygons' erosions (core/termination)
        circles = [o for o in obstacles if isinstance(o, Circle)]
        self._circle_centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self._circle_base = np.array([c.radius for c in circles], dtype=float)
        self._source = [o.geometry() for o in obstacles if not isinstance(o, Circle)]
        if grow >= 0:
            self._exact = _PolygonSet(self._source, grow)
            self._exact_circles = self._circles(grow)
            self._certain = None   # built when blocked_orientations first needs it
        else:
            # eroded one margin deeper, so this inner set also serves the certificates
            depth = GEOMETRIC_MARGIN - grow
            self._exact = _PolygonSet(self._erosions(depth), 0.0)
            self._exact_circles = self._circles(-depth)
            self._certain = (self._exact, self._exact_circles)
        self.polygons = self._exact.polygons
        self.edges = self._exact.edges
        self.edge_owner = self._exact.edge_owner
        # each polygon's bounding circle (before the offset ``grow``): a cheap lower bound
        self.bound_centers, self.bound_radii = self._exact.bound_centers, self._exact.bound_radii
        self.circle_centers, self.circle_radii = self._exact_circles

    def _erosions(self, depth: float) -> list:
        """Every polygon's erosion (``_eroded``), the termination condition asked before each."""
        eroded = []
        for polygon in self._source:
            if self._stop():
                raise Terminated(f"stopped while eroding {len(self._source)} polygons")
            eroded.extend(_eroded(polygon, depth))
        return eroded

    def _circles(self, grow: float):
        keep = self._circle_base + grow > 0
        return self._circle_centers[keep], self._circle_base[keep] + grow

    def _certain_sets(self):
        """The obstacles offset by grow - GEOMETRIC_MARGIN (inside the true offset by that margin)."""
        if self._certain is None:
            offset = self.grow - GEOMETRIC_MARGIN
            polygons = (_PolygonSet(self._source, offset) if offset >= 0 else
                        _PolygonSet(self._erosions(-offset), 0.0))
            self._certain = (polygons, self._circles(offset))
        return self._certain

    @property
    def empty(self) -> bool:
        return len(self.circle_radii) == 0 and len(self.polygons) == 0

    def points_inside(self, points: np.ndarray) -> np.ndarray:
        """Which points lie in the closed obstacle set (exact distances, no offset polygons)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        inside = np.zeros(len(points), dtype=bool)
        if len(self.circle_radii):
            # the (point, circle) pairs a k-d tree finds within the largest radius (plus a
            # relative margin over its rounding), then the same exact test on those alone:
            # the whole table took 4.5 s and gigabytes for 65,536 points and 3,506 circles
            scale = float(np.abs(points).max(initial=0.0) + np.abs(self.circle_centers).max())
            reach = float(self.circle_radii.max()) * (1 + 1e-9) + 1e-12 * (1.0 + scale)
            pairs = cKDTree(points).sparse_distance_matrix(cKDTree(self.circle_centers), reach,
                                                            output_type="ndarray")
            point, circle = pairs["i"], pairs["j"]
            distance = np.linalg.norm(points[point] - self.circle_centers[circle], axis=1)
            inside[point[distance <= self.circle_radii[circle]]] = True
        return inside | self._exact.contains_points(points)

    def coordinate_scale(self) -> float:
        """The largest coordinate magnitude of any point of the compiled set (0 when empty)."""
        circles = np.abs(self.circle_centers).max(axis=1, initial=0.0) + self.circle_radii
        return float(max(np.abs(self._exact.edges).max(initial=0.0) + self._exact.radius,
                         circles.max(initial=0.0)))

    def segment_contact(self, a: np.ndarray, b: np.ndarray, radius: float, slack: np.ndarray) -> np.ndarray:
        """(M,) bool: segment a[i]-b[i], thickened by ``radius``, certainly meets the set even when
        its true position lies up to ``slack[i]`` from the float one: a float distance must be
        that far inside the radius, and a segment that meets a polygon (exact predicates) must
        hold a point that deep inside it (found on its pieces inside, as a witness)."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        depth = radius - np.broadcast_to(np.asarray(slack, dtype=float), (len(a),))
        contact = np.zeros(len(a), dtype=bool)
        if len(self.circle_radii):
            distance = point_segment_distance(self.circle_centers[None], a[:, None], b[:, None])
            contact |= (distance - self.circle_radii <= depth[:, None]).any(axis=1)
        for index in range(len(self._exact.polygons)):
            distance = self._exact.segment_distance(index, a, b) - self._exact.radius
            meets = distance <= 0.0
            # a segment that meets it (distance <= 0) is in contact when depth >= 0; below, a witness
            contact |= distance <= depth
            if self._exact.radius == 0:
                for i in np.nonzero(meets & ~contact)[0]:
                    contact[i] = self._deep_point_on(index, a[i], b[i], -depth[i])
        return contact

    def polygons_hold(self, points: np.ndarray) -> np.ndarray:
        """(P,) bool: the point lies in a (closed) polygon of the set, grown by its radius (exact
        predicates where that radius is 0)."""
        return self._exact.contains_points(np.asarray(points, dtype=float).reshape(-1, 2))

    def _deep_point_on(self, index: int, a: np.ndarray, b: np.ndarray, depth: float) -> bool:
        """Some point of segment a-b lies inside polygon ``index`` farther than ``depth`` from its
        boundary, the float distance's own rounding taken off (samples of the pieces inside: a
        miss only leaves the contact unproved)."""
        polygon = self._exact.polygons[index]
        pieces = shapely.get_parts(shapely.intersection(shapely.LineString([a, b]), polygon))
        # line pieces (a lone point only touches), non-empty
        pieces = pieces[(shapely.get_type_id(pieces) == 1) & ~shapely.is_empty(pieces)]
        if not len(pieces):
            return False
        points = shapely.line_interpolate_point(pieces[:, None], np.linspace(0.0, 1.0, 17)[None], normalized=True).ravel()
        xy = shapely.get_coordinates(points)
        rounding = DISTANCE_ROUNDING * (self._exact.edge_scale[index] + np.abs(xy).max(axis=1))
        deep = shapely.distance(points, polygon.boundary) - rounding > depth
        return bool((deep & shapely.contains_xy(polygon, xy[:, 0], xy[:, 1])).any())

    def segment_clearance(self, a: np.ndarray, b: np.ndarray, exact_within: float = math.inf) -> np.ndarray:
        """Distance from each segment a[i]-b[i] to the obstacle set (exactly 0 when they meet).

        Beyond ``exact_within`` of a polygon's bounding circle the distance to that circle is
        returned instead: a lower bound, which is all a clearance certificate needs.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        clearance = np.full(len(a), np.inf)
        if len(self.circle_radii):
            distance = point_segment_distance(self.circle_centers[None], a[:, None], b[:, None])
            clearance = np.minimum(clearance, (distance - self.circle_radii).min(axis=1))
        shapes = self._exact
        for index in range(len(shapes.polygons)):
            # the distance to a polygon grown by r is its distance minus r (for any closed set)
            bound = (point_segment_distance(shapes.bound_centers[index], a, b) - shapes.bound_radii[index]
                     - shapes.radius)
            near = np.nonzero(bound <= exact_within)[0]
            far = np.ones(len(a), dtype=bool)
            far[near] = False
            clearance[far] = np.minimum(clearance[far], bound[far])
            if len(near):
                distance = shapes.segment_distance(index, a[near], b[near], exact_within + shapes.radius) - shapes.radius
                clearance[near] = np.minimum(clearance[near], distance)
        return np.maximum(clearance, 0.0)

    def blocked_orientations(self, pivots: np.ndarray, length: float, samples: int,
                             phase: float | None = None, arc_margin: float = 0.0) -> np.ndarray:
        """(P, K) bool: the link pivot[p] -> pivot[p] + length * (cos, sin)(phi_k) meets an obstacle.

        phi_k = phase + k * 2 pi / K (default phase: -pi + half a step, the cell centres).
        ``arc_margin`` > 0 (the certificate side) shrinks every blocked arc by that angle, and the
        arcs are those of obstacles offset GEOMETRIC_MARGIN less for a link that much shorter, so
        rounding cannot block a sample for coordinates within scene.MAX_COORDINATE (the arc ends'
        rounding stays under 1e-11 m there, see GEOMETRIC_MARGIN); ``arc_margin`` < 0 grows the
        arcs of the compiled set.
        """
        pivots = np.asarray(pivots, dtype=float).reshape(-1, 2)
        step = TWO_PI / samples
        phase = -math.pi + 0.5 * step if phase is None else phase
        if arc_margin > 0:
            shapes, (centers, radii) = self._certain_sets()
            length = length - GEOMETRIC_MARGIN
        else:
            shapes, (centers, radii) = self._exact, self._exact_circles
        full = np.zeros(len(pivots), dtype=bool)
        owners, centres, halves = [], [], []

        if len(radii):
            p, c = _pivot_circle_pairs(pivots, centers, radii, length)
            inside = _disk_arcs(pivots, p, centers[c], radii[c], length, owners, centres, halves)
            full[p[inside]] = True
        if len(shapes.polygons):
            full |= shapes.contains_points(pivots)
            if shapes.radius > 0 and len(shapes.corners):
                p, v = shapes.corners_near(pivots, length + shapes.radius + 1e-3)
                inside = _disk_arcs(pivots, p, shapes.corners[v], np.full(len(v), shapes.radius), length,
                                    owners, centres, halves)
                full[p[inside]] = True
            p, e = shapes.outer_edges_near(pivots, length + 1e-3)
            if len(p):
                _edge_arcs(pivots, p, shapes.outer_edges[e], length, owners, centres, halves)

        blocked = np.zeros((len(pivots), samples), dtype=bool)
        if owners:
            blocked = _rasterize_arcs(np.concatenate(owners), np.concatenate(centres),
                                      np.concatenate(halves) - arc_margin, len(pivots), samples,
                                      phase, step)
        blocked[full] = True
        return blocked


def _disk_arcs(pivots, p, disk_centers, disk_radii, length, owners, centres, halves) -> np.ndarray:
    """Append the orientation arcs of links from pivots[p] meeting closed disks; returns which
    pairs have the pivot inside its disk (all orientations blocked)."""
    delta = disk_centers - pivots[p]
    d = np.hypot(delta[:, 0], delta[:, 1])
    inside = d <= disk_radii
    near = ~inside & (d - disk_radii <= length)
    d, r, delta = d[near], disk_radii[near], delta[near]
    tangent_reached = length * length >= d * d - r * r
    half = np.where(tangent_reached, np.arcsin(np.clip(r / d, -1, 1)),
                    np.arccos(np.clip((length ** 2 + d * d - r * r) / (2 * length * d), -1, 1)))
    owners.append(p[near])
    centres.append(np.arctan2(delta[:, 1], delta[:, 0]))
    halves.append(half)
    return inside


def _edge_arcs(pivots, p, edges, length, owners, centres, halves) -> None:
    """Append the orientation arcs of links from pivots[p] meeting edges: the angular span of the
    part of the edge within the link's reach (a sub-segment, the reach disk being convex)."""
    start, end = edges[:, :2], edges[:, 2:]
    direction = end - start
    qa = np.einsum("ij,ij->i", direction, direction)
    # The quadratic |foot + t d - pivot|^2 = length^2 is solved about the foot of the
    # perpendicular from the pivot to the edge's line, not about the edge's start: from the start
    # its terms are |start - pivot|^2, up to 1e8 m^2 for an edge reaching 1e4 m away, whose
    # rounding (1e-8 m^2) moved the tangency by 5e-8 m (links missing such an edge by that much
    # were blocked). About the foot every term is of the link's size: the foot itself is off by
    # a few roundoffs of the coordinates (1e-11 m at 1e4 m) and the rest by roundoffs of the
    # length, far inside GEOMETRIC_MARGIN.
    to_start = start - pivots[p]
    foot_t = -np.einsum("ij,ij->i", to_start, direction) / qa
    rel = to_start + foot_t[:, None] * direction     # pivot -> the foot (perpendicular to d)
    qc = np.einsum("ij,ij->i", rel, rel) - length * length
    disc = -4 * qa * qc      # qb = 2 rel . d vanishes at the foot
    ok = disc >= 0
    root = np.sqrt(np.where(ok, disc, 0.0))
    s_lo = np.maximum(0.0, foot_t - root / (2 * qa))
    s_hi = np.minimum(1.0, foot_t + root / (2 * qa))
    ok &= s_lo <= s_hi
    rel = to_start   # the arc's ends below are measured from the start again, as s is
    p, rel, direction, s_lo, s_hi = p[ok], rel[ok], direction[ok], s_lo[ok], s_hi[ok]
    first = rel + s_lo[:, None] * direction
    second = rel + s_hi[:, None] * direction
    angle_first = np.arctan2(first[:, 1], first[:, 0])
    span = wrap_angle(np.arctan2(second[:, 1], second[:, 0]) - angle_first)
    owners.append(p)
    centres.append(angle_first + 0.5 * span)
    halves.append(0.5 * np.abs(span))


def _flatten_hits(hits):
    """(owner, hit) index pairs of a ball query's lists (hits[i]: what lies near query i)."""
    counts = np.fromiter((len(h) for h in hits), dtype=int, count=len(hits))
    if not counts.sum():
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return (np.repeat(np.arange(len(hits)), counts),
            np.concatenate([np.asarray(h, dtype=int) for h in hits if len(h)]))


def _pivot_circle_pairs(pivots: np.ndarray, centers: np.ndarray, radii: np.ndarray, length: float):
    """(pivot, circle) pairs whose circle comes within ``length`` of the pivot (gap <= length),
    in pivot order: a k-d tree finds the candidates within length + the largest radius (and a
    millimetre), the gap is then measured as the dense table measured it (which took gigabytes
    for 10^5 pivots among 2,597 circles)."""
    pairs = cKDTree(pivots).sparse_distance_matrix(cKDTree(centers), length + float(radii.max()) + 1e-3,
                                                   output_type="ndarray")
    order = np.lexsort((pairs["j"], pairs["i"]))
    p, c = pairs["i"][order].astype(np.int64), pairs["j"][order].astype(np.int64)
    gap = np.linalg.norm(centers[c] - pivots[p], axis=-1) - radii[c]
    near = gap <= length
    return p[near], c[near]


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
