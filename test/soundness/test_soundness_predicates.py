"""Soundness of the contact predicates: links through polygon vertices, along edges, touching
the base. The oracle is shapely on the exact segments (GEOS decides intersection with exact
orientation tests on the same floating-point coordinates), never the planner's geometry."""
import math

import numpy as np
import shapely
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fibration_ros.stages import certificates
from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.core.kinematics import joint_positions
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker
from oracles.independent_checker import check_trajectory, configuration_verdict, contact_depth

COARSE = Resolution(base_grid=96, lattice_cell=0.08, fiber_samples=32, search_step=0.1, orientation_bins=32)
ROUNDING = 1e-12   # m: distances this small are contact up to the rounding of the coordinates
# m: a contact this deep at the float positions holds wherever rounding put them (a certificate
# is owed); a shallower one, a touch, may be rounding's doing (unknown is the right answer too)
DEEP = 1e-9
SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _unit(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def _diamond_along(p, q, s1, s2, width):
    """A thin diamond whose long diagonal runs from p + s1 (q - p) to p + s2 (q - p)."""
    u = q - p
    normal = np.array([-u[1], u[0]]) / np.linalg.norm(u)
    v1, v2 = p + s1 * u, p + s2 * u
    middle = 0.5 * (v1 + v2)
    half = width * np.linalg.norm(v2 - v1)
    return polygon_obstacle([v1.tolist(), (middle + half * normal).tolist(), v2.tolist(),
                             (middle - half * normal).tolist()], name="diamond")


def _aligned_cases(rng, count):
    """Segments and polygons in degenerate position: along diagonals through two vertices (ends
    inside or beyond), collinear with an edge (overlapping or apart), through one vertex."""
    for _ in range(count):
        a = rng.uniform(-2, 2, 2)
        b = a + rng.uniform(0.2, 1.5) * _unit(rng.uniform(-math.pi, math.pi))
        kind = rng.integers(4)
        if kind == 0:       # diagonal through both vertices, the link reaching past or stopping inside
            s1, s2 = np.sort(rng.uniform(-0.3, 1.3, 2))
            obstacle = _diamond_along(a, b, s1, s2 + 1e-3, rng.uniform(1e-3, 0.05))
        elif kind == 1:     # a rectangle with one edge on the link's line
            s1, s2 = np.sort(rng.uniform(-1.0, 2.0, 2))
            u = b - a
            side = rng.choice([-1.0, 1.0]) * rng.uniform(0.01, 0.3) * np.array([-u[1], u[0]])
            p1, p2 = a + s1 * u, a + (s2 + 1e-3) * u
            obstacle = polygon_obstacle([p1.tolist(), p2.tolist(), (p2 + side).tolist(), (p1 + side).tolist()])
        elif kind == 2:     # a triangle with one vertex on the link, the rest on one side
            s = rng.uniform(-0.2, 1.2)
            u = b - a
            normal = rng.choice([-1.0, 1.0]) * np.array([-u[1], u[0]])
            vertex = a + s * u
            obstacle = polygon_obstacle([vertex.tolist(), (vertex + 0.3 * normal + 0.2 * u).tolist(),
                                         (vertex + 0.3 * normal - 0.2 * u).tolist()])
        else:               # a thin diamond crossing the link, one vertex exactly at an endpoint
            u = b - a
            end = a if rng.integers(2) else b
            obstacle = _diamond_along(end, end + rng.uniform(0.2, 0.6) * _unit(rng.uniform(-math.pi, math.pi)),
                                      0.0, 1.0, rng.uniform(1e-3, 0.05))
        yield a, b, obstacle


def test_segment_clearance_never_calls_a_touching_link_free():
    rng = np.random.default_rng(11)
    contacts, measured = 0, 0
    for a, b, obstacle in _aligned_cases(rng, 1500):
        line = shapely.LineString([a, b])
        # shapely's intersects decides with exact orientation tests; its distance does not
        # (it may be 0 for a rounding-level miss), so contact is judged by intersects alone
        meets = shapely.intersects(line, obstacle.geometry())
        distance = shapely.distance(line, obstacle.geometry())
        for radius in (0.0, 0.05):
            ours = ObstacleGeometry((obstacle,), radius).segment_clearance(a[None], b[None])[0]
            truth = max(distance - radius, 0.0)
            if meets or truth == 0.0 and radius > 0:
                contacts += 1
                assert ours == 0.0, (a, b, obstacle, radius, ours)
            else:
                measured += 1
                # exact distances, except that a near-degenerate case may be called contact
                assert ours == 0.0 and truth < ROUNDING or abs(ours - truth) < ROUNDING, (a, b, obstacle, ours, truth)
    assert contacts > 500 and measured > 500


def _arm_with_link_in_polygon(rng, along_edge=False):
    """An arm whose start puts one link along a thin diamond's long diagonal (through two of its
    vertices) or along a rectangle's edge; numpy draws keep the coordinates unrounded."""
    n = int(rng.integers(2, 5))
    lengths = tuple(rng.uniform(0.4, 1.0, n))
    start = rng.uniform(-math.pi, math.pi, n)
    link = int(rng.integers(n))
    points = joint_positions(lengths, start)
    p, q = points[link], points[link + 1]
    if along_edge:
        u = q - p
        side = rng.choice([-1.0, 1.0]) * rng.uniform(0.02, 0.3) * np.array([-u[1], u[0]])
        s1, s2 = np.sort(rng.uniform(-0.5, 1.5, 2))
        p1, p2 = p + s1 * u, p + (s2 + 0.05) * u
        obstacle = polygon_obstacle([p1.tolist(), p2.tolist(), (p2 + side).tolist(), (p1 + side).tolist()])
    else:
        s1 = rng.uniform(0.02, 0.6)
        obstacle = _diamond_along(p, q, s1, s1 + rng.uniform(0.1, 0.9), rng.uniform(1e-3, 0.05))
    radius = float(rng.choice([0.0, 0.0, 0.02]))
    scene = Scene(Arm(lengths, link_radius=radius), (obstacle,))
    # 1e-9 rad perturbations: the audit's colliding start survived them
    start[link] += rng.choice([0.0, 1e-9, -1e-9])
    goal = 0.5 * sum(lengths) * _unit(rng.uniform(-math.pi, math.pi))
    return scene, Query(tuple(start), tuple(goal), 0.05)


def test_the_start_check_catches_links_through_vertices_and_along_edges():
    rng = np.random.default_rng(5)
    deep = 0
    for case in range(2000):
        scene, query = _arm_with_link_in_polygon(rng, along_edge=case % 2 == 1)
        verdict = configuration_verdict(scene, query.start, ROUNDING)
        start = np.array(query.start)
        checker = ArmChecker(scene)
        certificate = certificates.check_start(checker.link_contacts(start)[0], checker.float_clearances(start)[0])
        if verdict == "collides" and contact_depth(scene, start) > DEEP:
            deep += 1
            assert certificate is not None and certificate.reason is Reason.START_IN_COLLISION
        elif verdict == "free":
            assert certificate is None
    # the diamonds (half the cases) hold the link deep inside; a link along an edge only touches
    assert deep > 900, deep


@SETTINGS
@given(st.integers(0, 2 ** 32 - 1), st.booleans())
def test_a_start_with_a_link_through_polygon_vertices_or_along_an_edge_is_in_collision(seed, along_edge):
    scene, query = _arm_with_link_in_polygon(np.random.default_rng(seed), along_edge)
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=0.5)
    verdict = configuration_verdict(scene, query.start, ROUNDING)
    event(f"start {verdict}: {result.status.value}")
    if verdict == "collides" and contact_depth(scene, query.start) > DEEP:
        assert result.status is Status.INFEASIBLE and result.certificate.reason is Reason.START_IN_COLLISION, result.message
    if verdict != "free":
        assert result.status is not Status.FEASIBLE, result.message
    if result.status is Status.FEASIBLE:
        report = check_trajectory(scene, query, result.trajectory.positions)
        assert report.ok, report.detail


@st.composite
def base_touching_scenes(draw):
    """Obstacles through the base: a polygon vertex or edge at the origin, a circle around or
    through it, or an obstacle a hair away from it."""
    n = draw(st.integers(2, 4))
    lengths = tuple(draw(st.floats(0.4, 1.0)) for _ in range(n))
    turn = draw(st.floats(-math.pi, math.pi))
    u, v = _unit(turn), _unit(turn + math.pi / 2)
    gap = draw(st.sampled_from([0.0, 0.0, 1e-9, 1e-6]))
    size = draw(st.floats(0.05, 0.5))
    kind = draw(st.integers(0, 2))
    offset = gap * u
    if kind == 0:     # a triangle with a vertex at the base
        corners = [offset, offset + size * (u + 0.5 * v), offset + size * (u - 0.5 * v)]
    elif kind == 1:   # a square with an edge through the base
        corners = [offset - size * v, offset + size * v, offset + size * (u + v), offset + size * (u - v)]
    else:             # a diamond with a vertex at the base
        corners = [offset, offset + size * (u + v), offset + size * 2 * u, offset + size * (u - v)]
    obstacles = [polygon_obstacle([c.tolist() for c in corners], name="at_base")]
    if draw(st.booleans()):
        radius = draw(st.floats(0.05, 0.4))
        obstacles.append(circle_obstacle((-(radius + gap) * u).tolist(), radius, "ball"))
    scene = Scene(Arm(lengths, link_radius=draw(st.sampled_from([0.0, 0.01]))), tuple(obstacles))
    # pointing away from the obstacles, or anywhere
    first = turn + math.pi / 2 if draw(st.booleans()) else draw(st.floats(-math.pi, math.pi))
    start = (first,) + tuple(draw(st.floats(-0.5, 0.5)) for _ in range(n - 1))
    return scene, Query(start, tuple(joint_positions(lengths, np.array(start))[-1]), 0.05)


@SETTINGS
@given(base_touching_scenes())
def test_obstacles_touching_the_base(problem):
    """The goal is the start's own tip: a free start is a solved problem, so any proof is wrong;
    a start deep in an obstacle must be reported in collision; one that only touches may be
    unknown (rounding may have put it there), never feasible."""
    scene, query = problem
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=0.5)
    verdict = configuration_verdict(scene, query.start, ROUNDING)
    event(f"start {verdict}: {result.status.value}")
    if verdict == "collides" and contact_depth(scene, query.start) > DEEP:
        assert result.status is Status.INFEASIBLE and result.certificate.reason is Reason.START_IN_COLLISION
        return
    if verdict == "collides":   # touching only: rounding may have done it
        assert result.status is not Status.FEASIBLE, result.message
        return
    # an edge through the base passes it within rounding: either answer is right there
    if verdict == "free":
        assert result.status is not Status.INFEASIBLE, result.message
    if result.status is Status.FEASIBLE:
        report = check_trajectory(scene, query, result.trajectory.positions)
        assert report.ok, report.detail


def test_the_audit_diamond_start_is_in_collision():
    """The audit's case: link 2 lies along the long diagonal of a thin diamond, 0.3 m inside
    (the old strict crossing test gave it clearance 1.4e-17 and a "feasible" answer)."""
    lengths = (1.0, 1.0, 0.6)
    start = (0.59, 0.7, -0.6)
    points = joint_positions(lengths, np.array(start))
    diamond = _diamond_along(points[1], points[2], 0.3, 0.6, 0.02)
    scene = Scene(Arm(lengths), (diamond,))
    line = shapely.LineString(points[1:3])
    assert shapely.intersects(line, diamond.geometry())
    result = FibrationPlanner(scene).plan(Query(start, (-1.0, 1.5), 0.02), time_budget=1.0)
    assert result.status is Status.INFEASIBLE and result.certificate.reason is Reason.START_IN_COLLISION
