"""Dense outlines (hundreds to thousands of vertices, traced like a camera's: benchmarks/
dense_inputs.outline) at scale, and still sound: the indexed distances and the tree-found pairs
give what the full tables gave, bit for bit, and the shortcuts that approximate err on their
use's side (a simplified erosion candidate lies inside the true erosion; a disk said inside one
grown obstacle is inside it). The timing is the benchmarks' (dense_inputs.py), never asserted."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from benchmarks.dense_inputs import random_outlines
from fibration_ros.core import geometry
from fibration_ros.core.obstacle_union import disks_inside_one
from fibration_ros.core.scene import circle_obstacle


def _full_segment_distance(polygon_set, index, a, b):
    """The distance of every segment to polygon ``index`` from every edge (the table the edge
    index replaced), 0 when they meet or a segment lies inside."""
    edges = polygon_set.edges_of[index]
    d = geometry.segment_segment_distance(a[:, None], b[:, None], edges[None, :, :2], edges[None, :, 2:]).min(axis=1)
    polygon = polygon_set.polygons[index]
    middle = 0.5 * (a + b)
    inside = shapely.intersects_xy(polygon, a[:, 0], a[:, 1]) | shapely.intersects_xy(polygon, *middle.T)
    return np.where(inside | (d == 0), 0.0, np.maximum(d, np.finfo(float).tiny))


def test_indexed_distances_are_the_full_tables():
    rng = np.random.default_rng(1)
    polygons = [o.geometry() for o in random_outlines(rng, 3, (800, 3000))]
    shapes = geometry._PolygonSet(polygons, 0.0)
    a = rng.uniform(-3, 3, (600, 2))
    b = a + rng.uniform(-1.0, 1.0, (600, 2))
    points = rng.uniform(-3, 3, (2000, 2))
    for index in range(len(polygons)):
        np.testing.assert_array_equal(shapes.segment_distance(index, a, b), _full_segment_distance(shapes, index, a, b))
        capped = shapes.segment_distance(index, a, b, beyond=0.1)
        exact = _full_segment_distance(shapes, index, a, b)
        assert (capped <= exact).all() and (capped[exact <= 0.1] == exact[exact <= 0.1]).all()
        edges = shapes.edges_of[index]
        full = geometry._point_segment_distance_xy(points[:, None, 0], points[:, None, 1], *edges.T[:, None]).min(axis=1)
        full = np.where(shapely.intersects_xy(polygons[index], points[:, 0], points[:, 1]), 0.0, full)
        measured = shapes.distance_to_points(index, points, 0.2)
        near = full <= 0.2
        assert (measured[near] == full[near]).all() and np.isinf(measured[~near]).all()


def _all_pairs_blocked(geometry_set, pivots, length, samples, arc_margin):
    """blocked_orientations from every (pivot, edge) and (pivot, corner) pair (no trees)."""
    shapes, (centers, radii) = (geometry_set._certain_sets() if arc_margin > 0
                                else (geometry_set._exact, geometry_set._exact_circles))
    length = length - geometry.GEOMETRIC_MARGIN if arc_margin > 0 else length
    step = geometry.TWO_PI / samples
    owners, centres, halves = [], [], []
    full = shapes.contains_points(pivots)
    if shapes.radius > 0:
        p, v = np.divmod(np.arange(len(pivots) * len(shapes.corners)), len(shapes.corners))
        inside = geometry._disk_arcs(pivots, p, shapes.corners[v], np.full(len(v), shapes.radius), length,
                                     owners, centres, halves)
        full[p[inside]] = True
    p, e = np.divmod(np.arange(len(pivots) * len(shapes.outer_edges)), len(shapes.outer_edges))
    geometry._edge_arcs(pivots, p, shapes.outer_edges[e], length, owners, centres, halves)
    blocked = geometry._rasterize_arcs(np.concatenate(owners), np.concatenate(centres),
                                       np.concatenate(halves) - arc_margin, len(pivots), samples,
                                       -math.pi + 0.5 * step, step)
    blocked[full] = True
    return blocked


@pytest.mark.parametrize("grow, arc_margin", [(0.0, 0.0), (0.03, 0.0), (-0.02, 1e-9)])
def test_blocked_arcs_from_the_trees_are_those_of_every_pair(grow, arc_margin):
    rng = np.random.default_rng(2)
    obstacles = tuple(random_outlines(rng, 2, (300, 700)))
    compiled = geometry.ObstacleGeometry(obstacles, grow)
    pivots = rng.uniform(-3, 3, (150, 2))
    found = compiled.blocked_orientations(pivots, 0.8, 64, arc_margin=arc_margin)
    np.testing.assert_array_equal(found, _all_pairs_blocked(compiled, pivots, 0.8, 64, arc_margin))
    assert found.any() and not found.all()


def test_circle_pairs_from_the_trees_are_the_dense_tables():
    rng = np.random.default_rng(3)
    pivots, centres = rng.uniform(-4, 4, (3000, 2)), rng.uniform(-4, 4, (800, 2))
    radii = rng.uniform(0.01, 0.05, 800)
    gap = np.linalg.norm(centres[None] - pivots[:, None], axis=-1) - radii[None]
    expected = np.nonzero(gap <= 0.6)
    found = geometry._pivot_circle_pairs(pivots, centres, radii, 0.6)
    np.testing.assert_array_equal(found[0], expected[0])
    np.testing.assert_array_equal(found[1], expected[1])


def test_erosions_of_dense_outlines_lie_inside_the_true_erosion():
    """Every point sampled in an erosion's pieces (inside and on their boundaries) lies in the
    polygon at least the depth from its boundary (shapely's point distances: no offset shape),
    and the erosion is no empty claim."""
    rng = np.random.default_rng(4)
    for polygon in [o.geometry() for o in random_outlines(rng, 4, (300, 3000))]:
        depth = float(rng.uniform(0.005, 0.05))
        pieces = geometry._eroded(polygon, depth)
        assert pieces, "a 0.15-0.4 m outline eroded by at most 5 cm is not empty"
        assert sum(p.area for p in pieces) >= 0.5 * polygon.buffer(-depth).area
        for piece in pieces:
            boundary = shapely.line_interpolate_point(piece.exterior, np.linspace(0, 1, 400), normalized=True)
            x0, y0, x1, y1 = piece.bounds
            inner = shapely.points(rng.uniform((x0, y0), (x1, y1), (400, 2)))
            inner = inner[shapely.contains(piece, inner)]
            for points in (boundary, inner):
                assert shapely.contains(polygon, points).all()
                assert (shapely.distance(points, polygon.boundary) >= depth).all()


def test_a_disk_said_inside_one_grown_obstacle_is_inside_it():
    rng = np.random.default_rng(5)
    obstacles = random_outlines(rng, 4, (300, 2000)) + [circle_obstacle((2.0, -2.0), 0.3)]
    grow = 0.03
    centres = rng.uniform(-3, 3, (4000, 2))
    radii = rng.uniform(0.0, 0.1, 4000)
    inside = disks_inside_one(obstacles, grow, centres, radii)
    assert inside.sum() > 50
    angle = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    shapes = [o.geometry() for o in obstacles]
    for centre, radius in zip(centres[inside], radii[inside]):
        ring = shapely.points(centre + radius * np.stack([np.cos(angle), np.sin(angle)], axis=1))
        nearest = np.min([shapely.distance(ring, shape) for shape in shapes], axis=0)
        assert (nearest <= grow + 1e-12).all()
