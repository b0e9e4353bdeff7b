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
