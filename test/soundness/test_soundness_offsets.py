"""Soundness where obstacles are offset: thick links (grown obstacles) and the Lipschitz margins of
conservative cells (eroded obstacles). The adversarial cases are the ones where shapely's
buffers are not bounds: pockets and notches shallower than 1% of the offset (GEOS fills them),
reflex corners of 1-1.5 fillet quanta (one wide chord), and gaps within 1e-6 of the link's
diameter. The oracles measure on the exact scene data (independent_checker)."""
import math

import numpy as np
import shapely
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from fibration_ros.stages import certificates
from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from oracles.independent_checker import (check_trajectory, configuration_verdict, point_signed_distances, reach_depth,
                                 segment_distances)

COARSE = Resolution(base_grid=96, lattice_cell=0.08, fiber_samples=32, search_step=0.1, orientation_bins=32)
FINE_BASE = Resolution(base_grid=384, lattice_cell=0.08, fiber_samples=32, search_step=0.1, orientation_bins=32)
QUANTUM = math.pi / 16   # GEOS's fillet angle quantum at the planner's quad_segs = 8
SETTINGS = settings(max_examples=15, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _rotate(points, angle, shift=(0.0, 0.0)):
    c, s = math.cos(angle), math.sin(angle)
    points = np.asarray(points, dtype=float)
    return (points @ np.array([[c, s], [-s, c]]) + np.asarray(shift)).tolist()


def _assert_no_wrong_answer(scene, query, result, solvable: bool):
    """A trajectory must pass the independent checker; a problem known to be solvable has no proof."""
    event(f"{result.status.value}" + (f" ({result.certificate.reason.value})" if result.certificate else ""))
    if result.status is Status.FEASIBLE:
        report = check_trajectory(scene, query, result.trajectory.positions)
        assert report.ok, report.detail
    if solvable:
        assert result.status is not Status.INFEASIBLE, result.message


# ---- pockets shallower than 1% of the link radius ------------------------------------------------

@st.composite
def goals_above_shallow_pockets(draw):
    """A straight arm whose thick tip hangs over a pocket (box or vee) in a wall; the pocket is
    what keeps the tip clear, and the goal is the start's own tip, so the query is solved."""
    n = draw(st.integers(2, 4))
    lengths = tuple(draw(st.floats(0.3, 1.0)) for _ in range(n))
    reach = sum(lengths)
    radius = draw(st.floats(0.02, 0.2))
    depth = draw(st.floats(0.001, 0.0099)) * radius
    clearance = draw(st.floats(0.1, 0.9)) * depth
    tolerance = draw(st.floats(0.1, 0.9)) * (depth - clearance)
    face = reach + radius + clearance - depth        # the wall's face, below the base
    bottom = face + depth
    if draw(st.booleans()):   # a box pocket, wide enough that its rims stay clear
        half = 2 * math.sqrt(2 * radius * depth) + 0.005
        pocket = [(-half, -face), (-half, -bottom), (half, -bottom), (half, -face)]
    else:                     # a vee, flat enough that its sides stay clear
        slope = 0.5 * math.acos((radius + 0.5 * clearance) / (radius + clearance))
        half = depth / math.tan(slope)
        pocket = [(-half, -face), (0.0, -bottom), (half, -face)]
    width = 2 * half + 1.0
    wall = [(-width, -face), *pocket, (width, -face), (width, -bottom - 0.3), (-width, -bottom - 0.3)]
    heading = draw(st.floats(-math.pi, math.pi))
    shell = _rotate(wall, heading + math.pi / 2)     # local -y (the arm) points along the heading
    scene = Scene(Arm(lengths, link_radius=radius), (polygon_obstacle(shell, name="wall"),))
    start = (heading,) + (0.0,) * (n - 1)
    goal = (reach * math.cos(heading), reach * math.sin(heading))
    assume(configuration_verdict(scene, start) == "free")
    return scene, Query(start, goal, tolerance)


@SETTINGS
@given(goals_above_shallow_pockets())
def test_a_goal_above_a_shallow_pocket_is_not_proved_unreachable(problem):
    scene, query = problem
    assert certificates.check_goal_region(scene, query) is None
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=0.5)
    _assert_no_wrong_answer(scene, query, result, solvable=True)


@st.composite
def thick_links_past_a_pocket(draw):
    """A 2R arm with a very thick link 1 (radius 4-6 m) swings past a wall only thanks to a pocket
    in it (depth under 1% of the radius); a circle behind the base closes the way round. The
    straight joint motion from start to goal is checked by the independent checker."""
    radius = draw(st.floats(4.0, 6.0))
    l1, l2 = 1.0, draw(st.floats(0.3, 0.7))
    depth = draw(st.floats(0.007, 0.0095)) * radius
    # how far the face reaches into the swept set: more than link 1 moves within a base cell
    # (l1 pi / 384 = 0.008), or the cell's own margin would hide a filled pocket
    excess = draw(st.floats(0.55, 0.85)) * depth
    face = l1 + radius - excess
    half = 2 * (math.sqrt(2 * excess * l1) + math.sqrt(2 * radius * excess)) + 0.05
    span = 6.0
    wall = [(face, -span), (face + 1.0, -span), (face + 1.0, span), (face, span), (face, half),
            (face + depth, half), (face + depth, -half), (face, -half)]
    heading = draw(st.floats(-math.pi, math.pi))
    behind = radius + 1.0 + 0.3
    obstacles = (polygon_obstacle(_rotate(wall, heading), name="wall"),
                 circle_obstacle([-behind * math.cos(heading), -behind * math.sin(heading)], 1.0, "behind"))
    scene = Scene(Arm((l1, l2), link_radius=radius), obstacles)
    # link 2 nearly folded back over link 1 (not fully: the goal would sit on the singular
    # inner boundary of the workspace)
    swing, elbow = 0.6, math.pi - 0.25
    start, end = (heading - swing, elbow), (heading + swing, elbow)
    tip = l1 * np.array([math.cos(end[0]), math.sin(end[0])]) + l2 * np.array(
        [math.cos(end[0] + elbow), math.sin(end[0] + elbow)])
    query = Query(start, tuple(tip), 0.01)
    witness = check_trajectory(scene, query, np.array([start, end]))
    assume(witness.ok)
    return scene, query


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(thick_links_past_a_pocket())
def test_a_thick_link_swinging_past_a_shallow_pocket_is_not_proved_stuck(problem):
    scene, query = problem
    result = FibrationPlanner(scene, FINE_BASE, max_refinements=0).plan(query, time_budget=1.0)
    _assert_no_wrong_answer(scene, query, result, solvable=True)


# ---- blocked orientations against grown and eroded obstacles --------------------------------

def _pocketed_polygon(rng):
    """A box with shallow box pockets and vee notches on its top and reflex zigzags of 1-1.5
    fillet quanta on its bottom, rotated and placed near the origin."""
    width, height = rng.uniform(0.6, 1.2), rng.uniform(0.3, 0.6)
    top = [(-width, height)]
    for x in np.linspace(-0.6, 0.6, 3) * width:
        depth, half = rng.uniform(2e-4, 2e-3), rng.uniform(0.02, 0.12)
        if rng.integers(2):
            top += [(x - half, height), (x - half, height - depth), (x + half, height - depth), (x + half, height)]
        else:
            top += [(x - half, height), (x, height - depth), (x + half, height)]
    top.append((width, height))
    bottom = [(width, -height)]
    x = width
    while x > -width + 0.3:
        # a vee whose bottom vertex turns by 1-1.5 quanta: the reflex corners the erosion rounds
        turn = rng.uniform(1.0, 1.5) * QUANTUM
        half = rng.uniform(0.05, 0.12)
        bottom += [(x - half, -height + half * math.tan(turn / 2)), (x - 2 * half, -height)]
        x -= 2 * half
    bottom.append((-width, -height))
    points = top + bottom
    return polygon_obstacle(_rotate(points, rng.uniform(-math.pi, math.pi), rng.uniform(-0.5, 0.5, 2)))


def _segments(pivots, length, samples, rows, columns):
    phi = -math.pi + (columns + 0.5) * 2 * math.pi / samples
    a = pivots[rows]
    return a, a + length * np.stack([np.cos(phi), np.sin(phi)], axis=1)


def _arc_ends(blocked):
    """Blocked samples with a free neighbour: where a too-wide arc would show."""
    return blocked & ~(np.roll(blocked, 1, axis=1) & np.roll(blocked, -1, axis=1))


def test_blocked_orientations_only_block_links_that_meet_the_offset_obstacle():
    rng = np.random.default_rng(23)
    checked = {"grown": 0, "eroded": 0}
    for _ in range(12):
        obstacle = _pocketed_polygon(rng)
        exact = obstacle.geometry()
        for grow in (rng.uniform(0.05, 0.3), -rng.uniform(0.01, 0.06)):
            geometry = ObstacleGeometry((obstacle,), grow)
            # pivots around the obstacle, at about the link length from its boundary
            length = rng.uniform(0.3, 1.0)
            anchor = np.asarray(shapely.get_coordinates(exact.exterior.segmentize(0.05)))
            pivots = anchor[rng.integers(len(anchor), size=400)] + (length + grow) * np.stack(
                [np.cos(angle := rng.uniform(-math.pi, math.pi, 400)), np.sin(angle)], axis=1)
            samples = 256
            blocked = geometry.blocked_orientations(pivots, length, samples, arc_margin=1e-9)
            rows, columns = np.nonzero(_arc_ends(blocked))
            a, b = _segments(pivots, length, samples, rows, columns)
            if grow > 0:
                # the thick link meets the obstacle: its exact distance is at most the radius
                assert (segment_distances((obstacle,), a, b) <= grow + 1e-12).all()
                checked["grown"] += len(a)
            else:
                # some point of the link lies at least -grow deep (the oracle proves it does not)
                assert reach_depth((obstacle,), a, b, -grow).all(), (obstacle, grow)
                checked["eroded"] += len(a)
    assert checked["grown"] > 500 and checked["eroded"] > 100


# ---- reflex corners of 1-1.5 quanta under erosion ----------------------------------------------

def test_eroded_obstacles_keep_every_point_at_least_the_erosion_deep_at_shallow_reflex_corners():
    """Points between GEOS's one wide fillet chord and the true arc around a reflex corner lie
    only 0.994 d deep; none may be called inside the erosion by d."""
    rng = np.random.default_rng(31)
    tested = 0
    for _ in range(25):
        turn = rng.uniform(1.0, 1.5) * QUANTUM
        depth = rng.uniform(0.01, 0.2)
        half = rng.uniform(3, 6) * depth
        # a box whose top has a vee: its bottom vertex is reflex, turning by ``turn``
        vertex = np.array([0.0, -4 * half * math.tan(turn / 2)])
        shell = [(-4 * half, 0.0), (0.0, vertex[1]), (4 * half, 0.0), (4 * half, -6 * half), (-4 * half, -6 * half)]
        heading = rng.uniform(-math.pi, math.pi)
        obstacle = polygon_obstacle(_rotate(shell, heading))
        corner = np.array(_rotate([vertex], heading))[0]
        # a fan of points just inside and just outside the circle of radius d around the corner
        radial = depth * rng.uniform(0.97, 1.01, 4000)
        angle = heading - math.pi / 2 + rng.uniform(-1.5, 1.5, 4000) * turn
        points = corner + radial[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        for grow in (-depth, 0.004 - depth):   # a bare erosion, and one partly given back by a radius
            inside = ObstacleGeometry((obstacle,), grow).points_inside(points)
            true_depth = -point_signed_distances((obstacle,), points)
            assert (true_depth[inside] >= -grow).all(), (turn / QUANTUM, depth, grow)
            tested += int(inside.sum())
    assert tested > 10000


# ---- thick links through gaps within 1e-6 of their diameter --------------------------------------

@st.composite
def arms_through_a_slot(draw):
    """A straight arm threading a slot in a wall that stretches past the arm's reach; the slot
    is the link's diameter plus or minus 1e-7..1e-6."""
    n = draw(st.integers(2, 4))
    lengths = tuple(draw(st.floats(0.3, 1.0)) for _ in range(n))
    reach = sum(lengths)
    radius = draw(st.floats(0.01, 0.1))
    excess = draw(st.floats(1e-7, 1e-6)) * draw(st.sampled_from([1.0, -1.0]))
    half = radius + 0.5 * excess
    near, thickness, span = 0.4 * reach, 0.1 * reach, 2 * reach
    heading = draw(st.floats(-math.pi, math.pi))
    walls = tuple(polygon_obstacle(_rotate([(near, side * half), (near + thickness, side * half),
                                            (near + thickness, side * span), (near, side * span)], heading),
                                   name=f"wall{side}") for side in (1, -1))
    scene = Scene(Arm(lengths, link_radius=radius), walls)
    direction = np.array([math.cos(heading), math.sin(heading)])
    threading = (heading,) + (0.0,) * (n - 1)
    return scene, threading, direction, excess


@SETTINGS
@given(arms_through_a_slot())
def test_thick_links_through_a_gap_a_hair_wider_or_narrower_than_their_diameter(problem):
    scene, threading, direction, excess = problem
    reach = scene.arm.total_length
    if excess > 0:
        # the arm threads the slot with 5e-8..5e-7 m to spare: the goal at its tip is reached
        assert configuration_verdict(scene, threading, 1e-9) == "free"
        query = Query(threading, tuple(reach * direction), 0.01)
        assert certificates.check_goal_region(scene, query) is None
        result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=0.5)
        _assert_no_wrong_answer(scene, query, result, solvable=True)
    else:
        # nothing fits: threading collides, and a goal beyond the wall is cut off from the base
        assert configuration_verdict(scene, threading, 1e-9) == "collides"
        result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(
            Query(threading, tuple(reach * direction), 0.01), time_budget=0.5)
        assert result.certificate.reason is Reason.START_IN_COLLISION
        folded = (threading[0] + math.pi,) + threading[1:]
        beyond = Query(folded, tuple((0.5 * reach + scene.arm.link_radius + 0.06) * direction), 0.01)
        assert configuration_verdict(scene, folded) == "free"
        assert certificates.check_goal_region(scene, beyond).reason is Reason.GOAL_REGION_DISCONNECTED
