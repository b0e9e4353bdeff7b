"""The budget holds on inputs that grow: far clutter costs nothing, long arms stay bounded.

Real geometry throughout: the goal-region certificate with its far obstacles pruned is compared
with the unpruned one on generated scenes, the bounded fiber hints with the whole component's,
and the long-arm and far-clutter scenes of test/benchmarks/budget_inputs.py are planned.
Speed itself is shown by that benchmark (no timed assertions here).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from shapely.geometry import Point

from fibration_ros.stages import certificates
from fibration_ros.search.answer_search import GOAL_HINT_CELLS, AnswerSearch
from fibration_ros.stages.base_stage import _axis
from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.search.goal_sampler import newton_target
from fibration_ros.stages.incremental import BlockedRows
from fibration_ros.planner import FibrationPlanner, forget_shared_caches
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.obstacle_union import base_distance_bound
from fibration_ros.core.scenario_file import load_scenario, parse_scenario
from fibration_ros.core.scene import Arm, Query, Scene, SceneError, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker

HERE = Path(__file__).resolve().parent
from benchmarks import budget_inputs  # noqa: E402
from repo_paths import SCENARIOS

SHARED = SCENARIOS


# ---- the goal-region certificate: pruned against unpruned ----------------------------------
def _unpruned_goal_region(scene: Scene, query: Query):
    """check_goal_region's verdict on every obstacle, none left out (the reference)."""
    if not scene.obstacles:
        return None
    grow = max(0.0, scene.arm.link_radius - certificates.MARGIN)
    grown, base_part = certificates._goal_region_sets(tuple(scene.obstacles), grow,
                                                      scene.arm.total_length + query.goal_tolerance)
    goal_disk = certificates._circumscribed_disk(query.goal, query.goal_tolerance)
    if grown.contains(goal_disk):
        return Reason.GOAL_IN_OBSTACLE
    if base_part is not None and not base_part.intersects(goal_disk):
        return Reason.GOAL_REGION_DISCONNECTED
    return None


def _random_polygon(rng, centre, size):
    """A convex polygon or a star around ``centre``."""
    count = int(rng.integers(3, 12))
    # jittered even angles: each gap under pi, so the radial polygon is simple
    angle = (np.arange(count) + rng.uniform(0, 0.8, count)) * 2 * math.pi / count
    radius = size * (rng.uniform(0.4, 1.0, count) if rng.random() < 0.5 else np.ones(count))
    if rng.random() < 0.3:   # a star: alternate radii over evenly spaced angles
        count = 2 * int(rng.integers(4, 12))
        angle = np.arange(count) * 2 * math.pi / count
        radius = size * np.where(np.arange(count) % 2 == 0, 1.0, rng.uniform(0.3, 0.7))
    points = np.asarray(centre) + radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return polygon_obstacle(points.tolist())


def _ring(centre, inner, outer, vertices=24):
    angle = np.arange(vertices) * 2 * math.pi / vertices
    circle = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return polygon_obstacle((np.asarray(centre) + outer * circle).tolist(),
                            [(np.asarray(centre) + inner * circle[::-1]).tolist()])


def _generated_scene(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    lengths = tuple(float(v) for v in rng.uniform(0.3, 1.2, n))
    total = sum(lengths)
    radius = 0.0 if rng.random() < 0.4 else float(rng.uniform(0.01, 0.1))
    obstacles = []
    for _ in range(int(rng.integers(3, 9))):
        # centres from the base to well beyond the reach, many near the reach's edge
        distance = rng.uniform(0, 2 * total + 1) if rng.random() < 0.6 else total + rng.normal(0, 0.3)
        direction = rng.uniform(0, 2 * math.pi)
        centre = abs(distance) * np.array([math.cos(direction), math.sin(direction)])
        size = float(rng.uniform(0.05, 0.6))
        if np.linalg.norm(centre) < size + radius + 0.05:
            continue   # keep the base free
        obstacles.append(circle_obstacle(centre.tolist(), size) if rng.random() < 0.4
                         else _random_polygon(rng, centre, size))
    goal_direction = rng.uniform(0, 2 * math.pi)
    goal = rng.uniform(0.0, total) * np.array([math.cos(goal_direction), math.sin(goal_direction)])
    if rng.random() < 0.35:
        # a ring around the goal (sometimes reaching past the arm's reach): cut off from the base
        inner = float(rng.uniform(0.1, 0.4))
        if np.linalg.norm(goal) > inner + 0.3 + radius:
            obstacles.append(_ring(goal, inner, inner + float(rng.uniform(0.05, 0.3))))
    elif rng.random() < 0.3 and obstacles:
        # the goal inside an obstacle
        target = obstacles[int(rng.integers(len(obstacles)))]
        goal = np.asarray(target.center if hasattr(target, "center") else np.mean(target.shell, axis=0))
    if np.linalg.norm(goal) > total:
        goal = goal * (total / np.linalg.norm(goal))
    tolerance = float(rng.choice([1e-3, 0.02, 0.1]))
    return Scene(Arm(lengths, link_radius=radius), tuple(obstacles)), Query((0.0,) * n, tuple(goal.tolist()),
                                                                             tolerance)


def test_pruned_goal_region_certificate_agrees_with_the_unpruned_one():
    """On generated scenes (obstacles from the base to twice the reach, many at its edge, rings
    that cut goals off, goals inside obstacles) the certificate with far obstacles left out
    gives the unpruned verdict: it never proves where the unpruned one does not, and proves
    wherever it does."""
    verdicts = {None: 0, Reason.GOAL_IN_OBSTACLE: 0, Reason.GOAL_REGION_DISCONNECTED: 0}
    pruned_some = 0
    for seed in range(160):
        scene, query = _generated_scene(seed)
        if certificates.check_reach(scene, query):
            continue
        reference = _unpruned_goal_region(scene, query)
        certificate = certificates.check_goal_region(scene, query)
        assert (certificate.reason if certificate else None) == reference, f"seed {seed}"
        verdicts[reference] += 1
        grow = max(0.0, scene.arm.link_radius - certificates.MARGIN)
        near, _ = certificates.goal_region_obstacles(scene.obstacles, grow, scene.arm.total_length,
                                                     query.goal_tolerance)
        pruned_some += len(near) < len(scene.obstacles)
    # the generator reaches every verdict, and the pruning had something to prune
    assert all(count >= 5 for count in verdicts.values()), verdicts
    assert pruned_some >= 40


def test_a_pruned_obstacle_meets_neither_disk():
    """What is left out lies beyond both disks the certificate looks at, grown by the offset
    (exact shapely distances against the pruning radius)."""
    for seed in range(60):
        scene, query = _generated_scene(seed)
        grow = max(0.0, scene.arm.link_radius - certificates.MARGIN)
        near, radius = certificates.goal_region_obstacles(scene.obstacles, grow, scene.arm.total_length,
                                                          query.goal_tolerance)
        reach_disk = certificates._circumscribed_disk((0.0, 0.0), scene.arm.total_length + query.goal_tolerance)
        goal_disk = certificates._circumscribed_disk(query.goal, query.goal_tolerance)
        for obstacle in set(scene.obstacles) - set(near):
            shape = obstacle.geometry()
            assert shape.distance(reach_disk) > grow and shape.distance(goal_disk) > grow
            assert shape.distance(Point(0, 0)) > radius - grow - 1e-6


def test_base_distance_bound_never_exceeds_the_distance():
    rng = np.random.default_rng(5)
    for _ in range(300):
        centre = rng.uniform(-20, 20, 2)
        size = float(rng.uniform(0.05, 5))
        obstacle = (circle_obstacle(centre.tolist(), size) if rng.random() < 0.3
                    else _random_polygon(rng, centre, size))
        bound = base_distance_bound(obstacle)
        exact = float(shapely.distance(Point(0, 0), obstacle.geometry()))
        assert 0.0 <= bound <= exact
        if not obstacle.geometry().envelope.intersects(Point(0, 0)) and hasattr(obstacle, "shell"):
            assert bound == pytest.approx(exact, abs=1e-8)   # a polygon outside its box: the distance


def test_goal_in_a_many_vertex_obstacle_beside_thick_links_is_still_proved():
    """Too many vertices to unite grown: the ungrown obstacles (an inner set) still prove the
    goal inside one, and the certificate says it did not grow them."""
    star = polygon_obstacle(budget_inputs.star((1.5, 0.0), 4096, 0.6, 0.4))
    scene = Scene(Arm((1.0, 1.0), link_radius=0.05), (star,))
    certificate = certificates.check_goal_region(scene, Query((0.0, 0.0), (1.5, 0.0), 0.02))
    assert certificate is not None and certificate.reason is Reason.GOAL_IN_OBSTACLE
    assert certificate.evidence["grown_by"] == 0.0 and "grown" not in certificate.explanation
    assert certificates.check_goal_region(scene, Query((0.0, 0.0), (0.5, 0.9), 0.02)) is None


# ---- far clutter: nothing compiled, the same answers --------------------------------------
def test_far_clutter_changes_no_answer_and_is_never_compiled():
    """paper_5r's polygons and 16 far stars: every part of the planner leaves the stars out
    (the blocked rows of every pivot in reach, the goal region), and the answer is the one
    without them."""
    data = {**budget_inputs.PAPER_5R, "obstacles": budget_inputs.PAPER_5R_OBSTACLES}
    stars = budget_inputs.far_stars(vertices=512)
    near = parse_scenario(data)
    cluttered = parse_scenario({**data, "obstacles": budget_inputs.PAPER_5R_OBSTACLES + stars})
    arm = cluttered.scene.arm
    far = cluttered.scene.obstacles[len(budget_inputs.PAPER_5R_OBSTACLES):]
    rows = BlockedRows(np.zeros((1, 2)), arm.total_length, 64, arm.link_radius)
    reach = arm.total_length * np.array([[1.0, 1.0], [-1.0, -1.0]])   # a box round the reach disk
    assert rows.within_reach(far, reach) == ()
    assert certificates.goal_region_obstacles(far, 0.0, arm.total_length, 0.02)[0] == ()
    forget_shared_caches()
    results = [FibrationPlanner(s.scene).plan(s.query, time_budget=5.0) for s in (near, cluttered)]
    assert results[0].status is results[1].status is Status.FEASIBLE


def test_far_stars_of_4096_points_answer():
    data, _ = budget_inputs.scenes()["far_stars_5r"]
    scenario = parse_scenario(data)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=2.0)
    assert result.status is Status.FEASIBLE


# ---- long arms ------------------------------------------------------------------------------
def test_the_straight_arm_reaching_a_goal_past_the_reach_is_found():
    """A 24 m 3R arm, the goal 24.01 m out with a 0.02 m tolerance: only nearly straight arms
    reach it. The goal sampler aims inside the tolerance disk, and the answer is a verified
    trajectory (it was unknown: no goal configuration was ever drawn)."""
    data, budget = budget_inputs.scenes()["long_3r"]
    scenario = parse_scenario(data)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    assert result.status is Status.FEASIBLE
    tip = np.sum([l * np.array([math.cos(a), math.sin(a)]) for l, a in
                  zip(scenario.scene.arm.link_lengths, np.cumsum(result.trajectory.positions[-1]))], axis=0)
    assert np.linalg.norm(tip - np.asarray(scenario.query.goal)) <= scenario.query.goal_tolerance


def test_newton_targets_lie_in_reach_and_in_the_tolerance():
    """Every tip within the accepted error of the target is within the tolerance of the goal,
    and the target is reachable (inside the reach annulus)."""
    rng = np.random.default_rng(9)
    for _ in range(2000):
        lengths = rng.uniform(0.1, 10, int(rng.integers(2, 6)))
        total, inner = lengths.sum(), max(0.0, 2 * lengths.max() - lengths.sum())
        tolerance = float(10 ** rng.uniform(-6, 0))
        radius = rng.choice([total, inner]) + rng.uniform(-1.2, 1.2) * tolerance
        angle = rng.uniform(0, 2 * math.pi)
        goal = max(radius, 0.0) * np.array([math.cos(angle), math.sin(angle)])
        target, accept = newton_target(lengths, goal, tolerance)
        assert 0 < accept <= 0.2 * tolerance
        if np.linalg.norm(target - goal) > 0:
            assert inner <= np.linalg.norm(target) <= total
        assert np.linalg.norm(target - goal) + accept < tolerance


def test_fiber_hints_agree_with_the_whole_component():
    """The windowed hints are the whole component's (the reference unpacks it all and sorts
    every pair), on paper_3r's real chain, for goals across the reach."""
    scenario = load_scenario(SHARED / "paper_3r.yaml")
    planner = FibrationPlanner(scenario.scene)
    stages = planner.stage_workspaces(scenario.query.start)
    tips, pivots = stages[-1], stages[-2]
    checker = ArmChecker(scenario.scene)
    rng = np.random.default_rng(3)
    compared = 0
    for _ in range(12):
        goal = rng.uniform(-2.0, 2.0, 2)
        search = AnswerSearch(checker, goal, 0.02, np.asarray(scenario.query.start))
        expected = _whole_component_hints(search, tips, pivots)
        found = search._fiber_hints(tips, pivots)
        assert found.shape == expected.shape
        # the same hints (ties in distance may come in another order)
        assert {tuple(np.round(h, 9)) for h in found} == {tuple(np.round(h, 9)) for h in expected}
        compared += len(found)
    assert compared > 0


def _whole_component_hints(search, tips, pivots):
    """The hints as they were taken from the whole unpacked component."""
    component = tips.fiber_component
    rows, cols, k = np.nonzero(component)
    bins = component.shape[2]
    phi = -math.pi + (k + 0.5) * 2 * math.pi / bins
    ends = pivots.lattice.centers(rows, cols) + search.arm.link_lengths[-1] * np.stack([np.cos(phi), np.sin(phi)],
                                                                                      axis=1)
    distance = np.linalg.norm(ends - search.goal, axis=1)
    nearest = np.argsort(distance)[:GOAL_HINT_CELLS]
    nearest = nearest[distance[nearest] <= search.tolerance + 2 * pivots.lattice.cell]
    proximal = pivots.representative_configurations(rows[nearest], cols[nearest])
    hints = np.hstack([proximal, (phi[nearest] - proximal.sum(axis=1))[:, None]])
    return hints[~np.isnan(hints).any(axis=1)]


@pytest.mark.parametrize("name", ["long_caged_04r_612", "long_caged_04r_612_20m"])
def test_long_arms_answer_soundly_within_their_deadline_checks(name):
    """24 m and 20 m 4R arms (caged_04r_612 scaled: not known feasible or infeasible; its 1 m
    original needs a finer chain to prove): the whole chain, its guide and the heuristic run on
    the largest lattices and an answer comes (unknown: the budget ran out, never an exception).
    A 0.05 s budget stops at a deadline check instead of building the chain."""
    data, budget = budget_inputs.scenes()[name]
    scenario = parse_scenario(data)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=budget)
    assert result.status in (Status.UNKNOWN, Status.INFEASIBLE)
    quick = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.05)
    assert quick.status is Status.UNKNOWN and quick.unknown_reason is Reason.TIMEOUT


# ---- rounding: edges reaching far, limit tilings -------------------------------------------
def test_links_missing_an_edge_reaching_1e4_m_away_are_not_blocked():
    """A link that ends 2e-9 .. 1e-7 m short of a long edge (its ends up to 1e4 m away) is free
    on the certificate side (arc_margin > 0), and one that crosses it by as much is blocked on
    the exact side: the arc ends' rounding stays within the 1e-9 m margin."""
    rng = np.random.default_rng(11)
    for _ in range(3000):
        far = rng.uniform(1e3, 9990.0)
        y = rng.uniform(0.5, 3.0)
        x0 = rng.uniform(-5.0, 5.0)
        edge = polygon_obstacle([(x0 - far, y), (x0 + far, y), (x0 + far, y + 1), (x0 - far, y + 1)])
        geometry = ObstacleGeometry((edge,), 0.0)
        gap = rng.uniform(2e-9, 1e-7)
        short = geometry.blocked_orientations(np.zeros((1, 2)), y - gap, 4, phase=math.pi / 2, arc_margin=1e-12)
        assert not short[0, 0]
        long = geometry.blocked_orientations(np.zeros((1, 2)), y + gap, 4, phase=math.pi / 2)
        assert long[0, 0]


def test_limited_axes_are_tiled_to_their_ends():
    """The cells hold the whole interval up to 1e-13 rad, for widths just past a whole number
    of cells (10 cells x (1 + 1e-10) fell 1.2e-11 rad short at each end) and random ones."""
    rng = np.random.default_rng(2)
    cases = [(-0.3, -0.3 + 10 * (2 * math.pi / 256) * (1 + 1e-10), 256)]
    for _ in range(3000):
        grid = int(rng.choice([32, 64, 256, 1024, 2048]))
        lower = float(rng.uniform(-50, 50))
        cells = int(rng.integers(1, grid))
        width = cells * 2 * math.pi / grid * (1 + float(rng.choice([0.0, 1e-12, 1e-10, 1e-9, -1e-10, rng.random()])))
        if width < 2 * math.pi:
            cases.append((lower, lower + width, grid))
    for lower, upper, grid in cases:
        cells, origin, wraps = _axis((lower, upper), grid)
        assert not wraps and 1 <= cells <= grid
        step = 2 * math.pi / grid
        assert origin <= lower + 1e-13 and origin + cells * step >= upper - 1e-13


# ---- the scenario loader --------------------------------------------------------------------
def test_scenarios_load_as_the_pure_python_loader_reads_them(tmp_path):
    for path in sorted(SHARED.glob("*.yaml")):
        loaded = load_scenario(path)
        reference = parse_scenario(yaml.load(path.read_text(), Loader=yaml.SafeLoader), str(path))
        assert loaded == reference and loaded.name == reference.name
    big = tmp_path / "far_stars.yaml"
    data = {**budget_inputs.PAPER_5R, "name": "far", "obstacles": budget_inputs.far_stars(count=2, vertices=4096)}
    big.write_text(yaml.safe_dump(data, default_flow_style=None))
    assert load_scenario(big) == parse_scenario(yaml.load(big.read_text(), Loader=yaml.SafeLoader), str(big))


@pytest.mark.parametrize("points, message", [
    ([[0, 0], [1, 0], [1, "x"]], "point 2 must be a number"),
    ([[0, 0], [1, 0], [1, float("nan")]], "point 2 must be finite"),
    ([[0, 0], [1, 0], [1, 2e4]], "point 2 has a coordinate beyond"),
    ([[0, 0], [1, 0], [1]], r"point 2 must be a pair"),
    ([[0, 0], [1, 0], "ab"], r"point 2 must be a pair"),
])
def test_malformed_polygon_points_are_named(points, message):
    with pytest.raises(SceneError, match=message):
        polygon_obstacle(points, name="p")


def test_polygons_read_in_arrays_equal_point_by_point():
    rng = np.random.default_rng(4)
    for _ in range(50):
        polygon = _random_polygon(rng, rng.uniform(-5, 5, 2), 1.0)
        again = polygon_obstacle([list(p) for p in polygon.shell])
        assert again == polygon and all(isinstance(v, float) for p in again.shell for v in p)
