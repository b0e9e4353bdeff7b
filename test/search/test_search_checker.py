"""The search's compiled checker (clearance_kernel through SearchChecker) against the reference
checker (verify.ArmChecker: exact orientation signs, shapely's inside test) and the independent
clearance, on generated scenes: convex and concave polygons, polygons with holes, circles, thick
links, obstacles beyond the arm's reach, and links through vertices. The kernel may only differ
from them by floating-point rounding: its errors would cost the search time, and the planner
verifies every answer with the reference checker anyway, but a kernel that drifted from the
reference would send the search after paths that never verify."""
import math

import numpy as np
import pytest

from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.search.search_checker import SearchChecker
from fibration_ros.core.verify import ArmChecker
from oracles.independent_checker import Clearance, check_trajectory

ROUNDING = 1e-12   # m


def _star(rng, center, radius, points):
    angles = np.sort(rng.uniform(0, 2 * math.pi, points))
    radii = radius * rng.uniform(0.4, 1.0, points)   # concave, usually
    return (center + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)).tolist()


def _scene(seed: int) -> Scene:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    lengths = tuple(rng.uniform(0.3, 1.0, n))
    reach = sum(lengths)
    obstacles = []
    for _ in range(int(rng.integers(1, 6))):
        center = rng.uniform(-1.2, 1.2, 2) * reach
        kind = rng.integers(0, 3)
        if kind == 0:
            obstacles.append(circle_obstacle(center.tolist(), float(rng.uniform(0.05, 0.4))))
        elif kind == 1:
            obstacles.append(polygon_obstacle(_star(rng, center, rng.uniform(0.1, 0.6), int(rng.integers(3, 12)))))
        else:
            outer = rng.uniform(0.3, 0.7)
            square = [[center[0] - outer, center[1] - outer], [center[0] + outer, center[1] - outer],
                      [center[0] + outer, center[1] + outer], [center[0] - outer, center[1] + outer]]
            inner = 0.5 * outer
            hole = [[center[0] - inner, center[1] - inner], [center[0] - inner, center[1] + inner],
                    [center[0] + inner, center[1] + inner], [center[0] + inner, center[1] - inner]]
            obstacles.append(polygon_obstacle(square, holes=[hole]))
    return Scene(Arm(lengths, link_radius=float(rng.choice([0.0, 0.02, 0.2]))), tuple(obstacles))


@pytest.mark.parametrize("seed", range(40))
def test_clearances_match_the_reference_and_the_independent_clearance(seed):
    scene = _scene(seed)
    rng = np.random.default_rng(100 + seed)
    q = rng.uniform(-math.pi, math.pi, (400, scene.arm.n))
    for margin in (0.0, 0.01):
        kernel = SearchChecker(scene, margin).link_clearances(q)
        reference = ArmChecker(scene, margin).link_clearances(q)
        np.testing.assert_allclose(kernel, reference, rtol=0, atol=ROUNDING)
    # obstacles beyond the arm's reach get a lower bound (verify.far_obstacle_bound), all
    # others the distance: equal wherever a link comes within verify.FAR_MARGIN of an obstacle
    # (the independent clearance is signed: a depth inside counts below -radius, the checkers stop at -radius)
    independent = np.maximum(Clearance(scene).of(q), -scene.arm.link_radius)
    kernel = kernel.min(axis=1) + 0.01
    assert (kernel <= independent + 1e-9).all()
    near = independent < 0.05
    np.testing.assert_allclose(kernel[near], independent[near], rtol=0, atol=1e-9)


def test_links_through_polygon_vertices_and_along_edges_touch():
    """Links whose ends or interiors lie on a polygon's vertices or edges: clearance exactly 0
    with floating-point signs too, where the coordinates are exact."""
    square = polygon_obstacle([[1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [1.0, 0.5]])
    scene = Scene(Arm((1.0, 1.0)), (square,))
    touching = np.array([[0.0, 0.0],          # link 2 runs through the edge x = 1 and out at x = 2
                         [math.atan2(0.5, 1.0), -math.atan2(0.5, 1.0)]])   # link 1 ends on the vertex (1, 0.5)
    assert (SearchChecker(scene).link_clearances(touching).min(axis=1) == 0).all()


@pytest.mark.parametrize("seed", range(20))
def test_motion_checks_match_the_reference(seed):
    scene = _scene(seed)
    rng = np.random.default_rng(200 + seed)
    qa = rng.uniform(-math.pi, math.pi, (300, scene.arm.n))
    qb = qa + rng.normal(0.0, rng.choice([0.02, 0.2, 1.0]), qa.shape)
    kernel, reference = SearchChecker(scene, 0.01), ArmChecker(scene, 0.01)
    np.testing.assert_array_equal(kernel.certify_motions(qa, qb), reference.certify_motions(qa, qb))
    assert kernel.link_checks > 0


def test_a_motion_in_near_contact_is_certified_as_by_the_reference():
    """A 2R arm whose link 2 turns away from a wall 1e-7 m above it: certified only by intervals
    that shrink towards the start (verify's near-end floor), the same answer from the
    depth-first kernel."""
    wall = polygon_obstacle([[1.5, 1e-7], [3.0, 1e-7], [3.0, 1.0], [1.5, 1.0]])
    scene = Scene(Arm((1.0, 1.0)), (wall,))
    qa = np.array([[0.0, 0.0]])
    qb = np.array([[-0.5, 0.0]])
    assert SearchChecker(scene).certify_motions(qa, qb).tolist() == ArmChecker(scene).certify_motions(qa, qb).tolist() \
        == [True]
    # towards the wall: blocked at once
    assert SearchChecker(scene).certify_motions(qa, -qb).tolist() == [False]


def test_plans_through_the_kernel_are_accepted_by_the_independent_checker():
    for seed in range(12):
        scene = _scene(1000 + seed)
        rng = np.random.default_rng(seed)
        clearance = Clearance(scene)
        starts = rng.uniform(-math.pi, math.pi, (200, scene.arm.n))
        free = starts[clearance.of(starts) > 0.01]
        if not len(free):
            continue
        goal = tuple(rng.uniform(-0.8, 0.8, 2) * sum(scene.arm.link_lengths))
        query = Query(tuple(free[0]), goal, 0.02)
        result = FibrationPlanner(scene).plan(query, time_budget=2.0)
        if result.status is Status.FEASIBLE:
            report = check_trajectory(scene, query, result.trajectory.positions)
            assert report.ok, report.detail
