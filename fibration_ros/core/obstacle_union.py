"""Unions of the obstacles, grown or not, and lower bounds on their distance from the base: the
shapes the goal-region certificates read, built from inside (an inner approximation), and the
cheap distance bounds that leave out what lies beyond some radius.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from fibration_ros.core.geometry import DISTANCE_ROUNDING
from fibration_ros.core.scene import Circle, Obstacle


# distances from coordinates are taken down by this, relative to their magnitude, plus 1e-9 m:
# a float hypot or point-segment distance is off by a few units of roundoff
_DISTANCE_SLACK = 1e-12


def base_distance_bound(obstacle: Obstacle) -> float:
    """A lower bound (>= 0) on the distance from the base (the origin) to the closed obstacle,
    from its coordinates alone (no shapely geometry, a few microseconds per thousand vertices).

    A circle: its centre's distance less its radius. A polygon: when the origin lies outside
    its shell's bounding box it lies outside the polygon, whose distance is then that to the
    shell's edges; otherwise 0 (the polygon may hold the base: nothing is claimed). Each is
    taken down by the float rounding, so the bound errs low: callers that drop obstacles beyond
    some radius by it keep every obstacle that comes within that radius.
    """
    if isinstance(obstacle, Circle):
        (x, y), radius = obstacle.center, obstacle.radius
        scale = abs(x) + abs(y) + radius
        return max(0.0, math.hypot(x, y) - radius - _DISTANCE_SLACK * scale - 1e-9)
    shell = np.asarray(obstacle.shell, dtype=float)
    low, high = shell.min(axis=0), shell.max(axis=0)
    if (low <= 0.0).all() and (high >= 0.0).all():
        return 0.0
    following = np.roll(shell, -1, axis=0)
    direction = following - shell
    squared = np.einsum("ij,ij->i", direction, direction)
    # the foot of the perpendicular from the origin, clamped to each edge
    t = np.clip(-np.einsum("ij,ij->i", shell, direction) / np.where(squared > 0, squared, 1.0), 0.0, 1.0)
    foot = shell + t[:, None] * direction
    distance = float(np.hypot(foot[:, 0], foot[:, 1]).min())
    return max(0.0, distance - _DISTANCE_SLACK * float(np.abs(shell).max()) * 4 - 1e-9)


def obstacle_union(obstacles: Sequence[Obstacle], grow: float = 0.0, within: float = math.inf):
    """Union of the obstacles grown by ``grow`` >= 0, approximated from inside.

    A polygon grown by g is the polygon, the rectangles of width g on the outer side of its edges
    and the disks of radius g at its convex corners; each disk (and each circle obstacle) is
    replaced by an inscribed regular polygon, slightly shrunk so that rounded vertices stay
    inside. So every piece, and the union, lies in the true offset: an inner approximation, the
    side certificates need (shapely's positive buffer is not one: it fills shallow pockets).

    ``within``: only the union's part in the closed disk of that radius about the origin is
    asked for. A rectangle or corner disk lies within g of its edge or corner, so one whose edge
    (corner) is farther than ``within`` + g from the origin does not meet that disk and is left
    out (pieces are dropped whole, never cut: the union inside the disk is unchanged, and the
    result stays an inner approximation everywhere).
    """
    inset = 1.0 - 1e-12   # relative: vertices computed with cos/sin may sit an ulp outside
    shapes = []
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            shapes.append(_inscribed_polygon(obstacle.center, (obstacle.radius + grow) * inset))
            continue
        polygon = orient(obstacle.geometry(), 1.0)
        shapes.append(polygon)
        if grow <= 0:
            continue
        for ring in [polygon.exterior, *polygon.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            following = np.roll(xy, -1, axis=0)
            direction = following - xy
            length = np.hypot(direction[:, 0], direction[:, 1])
            keep = length > 0
            if math.isfinite(within):
                keep &= _edge_distance_bound(xy, following) <= within + grow
            # exterior CCW, holes CW: the obstacle is on the left, outward is to the right
            outward = np.stack([direction[keep, 1], -direction[keep, 0]], axis=1) / length[keep, None]
            offset = grow * inset * outward
            shapes.extend(shapely.polygons(np.stack([xy[keep], following[keep], following[keep] + offset,
                                                     xy[keep] + offset], axis=1)))
            into = xy - np.roll(xy, 1, axis=0)
            convex = into[:, 0] * direction[:, 1] - into[:, 1] * direction[:, 0] > 0
            if math.isfinite(within):
                convex &= np.hypot(xy[:, 0], xy[:, 1]) * (1 - 4 * _DISTANCE_SLACK) - 1e-9 <= within + grow
            shapes.extend(_inscribed_polygon(corner, grow * inset) for corner in xy[convex])
    return shapely.union_all(shapes) if shapes else Polygon()


def _inscribed_polygon(center, radius: float, vertices: int = 64) -> Polygon:
    angle = np.arange(vertices) * (2 * math.pi / vertices)
    return Polygon(np.asarray(center) + radius * np.stack([np.cos(angle), np.sin(angle)], axis=1))


def _edge_distance_bound(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(E,) lower bounds on the distances from the origin to the segments a[i] b[i]: every point
    of a segment lies within half its length of its nearer end (taken down for rounding)."""
    ends = np.minimum(np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1]))
    return (ends - 0.5 * np.hypot(*(b - a).T)) * (1 - 4 * _DISTANCE_SLACK) - 1e-9


def disks_inside_one(obstacles: Sequence[Obstacle], grow: float, points, radii) -> np.ndarray:
    """(P,) bool: the closed disk of radius ``radii[i]`` about ``points[i]`` lies inside one of
    the obstacles grown by ``grow`` >= 0, decided by signed distances alone (no union, no offset
    shape: the cost is the points times the obstacles whose boxes they come near).

    Let s be P's signed distance to a closed obstacle O (its distance outside, minus its depth
    dist(P, boundary) inside). Every X within rho of P has dist(X, O) <= max(0, s + rho): outside
    as the distance is 1-Lipschitz; inside, X within the depth is in O, and beyond it the point
    of segment PX at the depth is in O and |X - it| <= rho - depth. So s + rho <= grow puts the
    disk inside O grown by grow. Exact for one convex obstacle; a disk only the union of several
    grown obstacles holds, or one in a concave pocket the growth fills, is missed: a weaker claim,
    never a false one. The float distances are taken down by their rounding
    (``DISTANCE_ROUNDING`` of the coordinates' magnitude)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(points),))
    scale = np.abs(points).max(axis=1, initial=0.0)
    circles = [o for o in obstacles if isinstance(o, Circle)]
    inside = np.zeros(len(points), dtype=bool)
    if circles:
        centres = np.array([c.center for c in circles])
        radius = np.array([c.radius for c in circles])
        signed = np.hypot(points[:, None, 0] - centres[None, :, 0], points[:, None, 1] - centres[None, :, 1]) - radius
        rounding = DISTANCE_ROUNDING * (scale[:, None] + np.abs(centres).max(axis=1) + radius)
        inside |= (signed + rounding + radii[:, None] <= grow).any(axis=1)
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            continue
        shell = np.asarray(obstacle.shell)
        low, high = shell.min(axis=0) - grow, shell.max(axis=0) + grow
        # outside its box grown by grow a point's signed distance exceeds grow: no disk there
        near = np.flatnonzero(~inside & (points >= low).all(axis=1) & (points <= high).all(axis=1))
        if not len(near):
            continue
        polygon = obstacle.geometry()
        at = shapely.points(points[near])
        within = shapely.intersects(polygon, at)
        signed = np.where(within, -shapely.distance(at, polygon.boundary), shapely.distance(at, polygon))
        rounding = DISTANCE_ROUNDING * (scale[near] + float(np.abs(shell).max()))
        inside[near] |= signed + rounding + radii[near] <= grow
    return inside
