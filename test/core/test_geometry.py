import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from fibration_ros.core.geometry import ObstacleGeometry, point_segment_distance, segment_segment_distance
from fibration_ros.core.scene import circle_obstacle, polygon_obstacle

RNG = np.random.default_rng(7)
OBSTACLES = (
    circle_obstacle([0.5, 1.2], 0.3, "disk"),
    polygon_obstacle([[1.0, -1.0], [2.0, -0.8], [1.6, 0.2], [1.2, -0.2]], name="quad"),
    polygon_obstacle([[-2.2, -0.8], [-0.8, -0.8], [-0.8, 0.6], [-2.2, 0.6]],
                     [[[-1.9, -0.5], [-1.1, -0.5], [-1.1, 0.3], [-1.9, 0.3]]], name="ring"),
    # non-convex: an L shape
    polygon_obstacle([[0.0, -2.0], [0.8, -2.0], [0.8, -1.8], [0.2, -1.8], [0.2, -1.2], [0.0, -1.2]], name="L"),
)


def _union(grow=0.0):
    shapes = [Point(o.center).buffer(o.radius + grow, quad_segs=512) if hasattr(o, "radius")
              else o.geometry().buffer(grow, quad_segs=64) for o in OBSTACLES]
    return shapely.union_all(shapes)


def test_point_and_segment_distances_match_shapely():
    a, b, c, d = (RNG.uniform(-2, 2, (200, 2)) for _ in range(4))
    lines_ab = shapely.linestrings(np.stack([a, b], axis=1))
    lines_cd = shapely.linestrings(np.stack([c, d], axis=1))
    np.testing.assert_allclose(point_segment_distance(c, a, b), shapely.distance(shapely.points(c), lines_ab), atol=1e-12)
    np.testing.assert_allclose(segment_segment_distance(a, b, c, d), shapely.distance(lines_ab, lines_cd), atol=1e-12)


def test_segment_clearance_matches_shapely_for_circles_and_polygons_with_holes():
    geometry = ObstacleGeometry(OBSTACLES)
    a = RNG.uniform(-2.5, 2.5, (2000, 2))
    b = a + RNG.uniform(-0.8, 0.8, (2000, 2))
    expected = shapely.distance(shapely.linestrings(np.stack([a, b], axis=1)), _union())
    np.testing.assert_allclose(geometry.segment_clearance(a, b), expected, atol=2e-5)  # circle: 512-gon


def test_segment_inside_a_hole_is_free_and_inside_the_wall_collides():
    geometry = ObstacleGeometry(OBSTACLES)
    in_hole = geometry.segment_clearance(np.array([[-1.6, -0.2]]), np.array([[-1.4, 0.0]]))
    in_wall = geometry.segment_clearance(np.array([[-2.1, -0.7]]), np.array([[-2.0, -0.6]]))
    assert in_hole[0] > 0.1 and in_wall[0] == 0.0


@settings(max_examples=25, deadline=None)
@given(st.floats(0.1, 2.0), st.integers(16, 200))
def test_blocked_orientations_match_brute_force_intersection(length, samples):
    geometry = ObstacleGeometry(OBSTACLES)
    pivots = RNG.uniform(-2.5, 2.5, (60, 2))
    blocked = geometry.blocked_orientations(pivots, length, samples)
    phi = -math.pi + (np.arange(samples) + 0.5) * 2 * math.pi / samples
    ends = pivots[:, None] + length * np.stack([np.cos(phi), np.sin(phi)], axis=-1)[None]
    lines = shapely.linestrings(np.stack([np.repeat(pivots[:, None], samples, 1), ends], axis=2).reshape(-1, 2, 2))
    union = _union()
    expected = shapely.intersects(lines, union).reshape(60, samples)
    # the 512-gon differs from the true circle by < 2e-5: only grazing samples may differ
    grazing = np.abs(shapely.distance(lines, union.boundary)).reshape(60, samples) < 1e-4
    assert ((blocked != expected) & ~grazing).sum() == 0


def test_blocked_arcs_shrink_with_a_positive_margin():
    geometry = ObstacleGeometry(OBSTACLES)
    pivots = RNG.uniform(-2.5, 2.5, (200, 2))
    exact = geometry.blocked_orientations(pivots, 1.0, 128)
    shrunk = geometry.blocked_orientations(pivots, 1.0, 128, arc_margin=0.05)
    assert (shrunk <= exact).all() and shrunk.sum() < exact.sum()


def test_eroded_obstacles_lie_inside_the_true_erosion():
    """The certificates' soundness: an eroded point has the whole erosion disk in the obstacle."""
    delta = 0.07
    eroded = ObstacleGeometry(OBSTACLES, -delta)
    points = RNG.uniform(-2.5, 2.5, (20000, 2))
    inside = eroded.points_inside(points)
    assert inside.sum() > 500
    original = _union()
    depth = shapely.distance(shapely.points(points[inside]), original.boundary)
    assert (depth >= delta - 1e-9).all()
    assert shapely.contains_xy(original, points[inside][:, 0], points[inside][:, 1]).all()


def test_grown_obstacles_lie_inside_the_true_offset():
    grown = ObstacleGeometry(OBSTACLES, 0.05)
    points = RNG.uniform(-2.5, 2.5, (20000, 2))
    inside = grown.points_inside(points)
    distance = shapely.distance(shapely.points(points[inside]), _union())
    assert (distance <= 0.05 + 1e-9).all()
