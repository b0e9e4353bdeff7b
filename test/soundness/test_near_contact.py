"""Starts in near contact (clearance 1e-9 .. 1e-4) or on a joint limit: free, so never proved
infeasible when a path exists, and solved where a path obviously exists.

A start with clearance exactly 0 is a collision (obstacles are closed); one with clearance 1e-7
is free, and the motions leaving it must be certifiable (verify's bisection refines next to a
motion's ends) and goal configurations must exist that keep its near-contact links still (the
goal sampler holds the start's first joints). The referees are independent of the planner: the
independent checker (per-link conservative advancement, with a floor far below the start's
clearance), the joint-limit box, the witness motion a scene is built around, and the grid oracle
for proofs.
"""
import collections
import math

import numpy as np
import pytest

from repo_paths import TEST  # noqa: E402

HERE = TEST
from adversarial import harness  # noqa: E402
from oracles.independent_checker import check_trajectory, configuration_verdict, joint_positions, segment_distances  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.result import Reason, Status  # noqa: E402
from fibration_ros.core.scenario_file import Scenario, load_scenario, parse_scenario  # noqa: E402
from fibration_ros.core.scene import Circle, Scene  # noqa: E402

REPRODUCERS = ["thick_link_hair_gap_2r", "wall_slot_0.001_3r", "wall_slot_1em06_3r", "start_on_limit_2r"]
GAPS = [1e-9, 1e-7, 1e-5, 1e-4]


def _start_clearance(scene: Scene, start) -> float:
    points = joint_positions(scene.arm.link_lengths, np.asarray(start, dtype=float))
    return float(segment_distances(scene, points[:-1], points[1:]).min()) - scene.arm.link_radius


def _contact_post(scenario: Scenario, motion: np.ndarray, gap: float, rng) -> Circle | None:
    """A disk ``gap`` from one link of the start, behind the way that link leaves along the
    witness motion (so the motion stays free), or None when no link leaves squarely enough."""
    lengths = np.asarray(scenario.scene.arm.link_lengths)
    radius = scenario.scene.arm.link_radius
    here, after = joint_positions(lengths, motion[0]), joint_positions(lengths, motion[min(3, len(motion) - 1)])
    for k in rng.permutation(len(lengths)):
        s = rng.uniform(0.3, 0.9)
        point = here[k] + s * (here[k + 1] - here[k])
        velocity = after[k] + s * (after[k + 1] - after[k]) - point
        along = (here[k + 1] - here[k]) / lengths[k]
        normal = np.array([-along[1], along[0]])
        leaving = float(normal @ velocity)
        if abs(leaving) < 0.3 * np.linalg.norm(velocity):
            continue
        size = rng.uniform(0.05, 0.2)
        centre = point - math.copysign(1.0, leaving) * normal * (size + radius + gap)
        return Circle(tuple(map(float, centre)), float(size), "contact_post")
    return None


def near_contact_scene(seed: int, n: int, gap: float, limits: str = "none"):
    """(scenario with the start ``gap`` from a post, the same with the post 1e-3 farther back,
    the witness motion), or None. The witness (built by the harness, re-checked here with the
    post) is free, so the scene is feasible and "infeasible" is a wrong proof."""
    rng = np.random.default_rng(seed)
    made = harness.witness_scene(seed, n, limits=limits, obstacles=6, gap=(1e-2, 3e-2), pieces=1, turn=1.2)
    if made is None:
        return None
    base, motion = made
    post = _contact_post(base, motion, gap, rng)
    if post is None:
        return None
    scenes = []
    for push in (0.0, 1e-3):
        centre = np.asarray(post.center)
        # the post moves straight back from its nearest link point: the clearance grows by push
        direction = centre - _nearest_point(base.scene, motion[0], centre)
        moved = Circle(tuple(map(float, centre + push * direction / np.linalg.norm(direction))), post.radius,
                       post.name)
        scene = Scene(base.scene.arm, base.scene.obstacles + (moved,))
        scenes.append(Scenario(f"{base.name}_contact_{gap:g}_{push:g}", scene, base.query, expect="feasible"))
    clearance = _start_clearance(scenes[0].scene, base.query.start)
    if not 0 < clearance <= gap * (1 + 1e-6) or clearance < 0.5 * gap:
        return None     # another link came closer to the post than the one it was put beside
    if not check_trajectory(scenes[0].scene, base.query, motion):
        return None
    return scenes[0], scenes[1], motion


def _nearest_point(scene: Scene, q, centre):
    points = joint_positions(scene.arm.link_lengths, np.asarray(q, dtype=float))
    a, b = points[:-1], points[1:]
    t = np.clip(((centre - a) * (b - a)).sum(axis=1) / ((b - a) ** 2).sum(axis=1), 0.0, 1.0)
    nearest = a + t[:, None] * (b - a)
    return nearest[np.argmin(np.linalg.norm(nearest - centre, axis=1))]


def _scenes(n: int, gap: float, limits: str, count: int, first_seed: int):
    found, seed = [], first_seed
    while len(found) < count:
        made = near_contact_scene(seed, n, gap, limits)
        if made is not None:
            found.append(made)
        seed += 1
    return found


@pytest.mark.parametrize("name", REPRODUCERS)
def test_reproducers_are_solved_and_independently_verified(name):
    scenario = load_scenario(HERE / "adversarial" / f"{name}.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=2.0)
    assert result.status is Status.FEASIBLE, result.message
    assert harness.check_feasible(scenario, result) is None


def test_a_thick_link_flush_against_a_wall_is_no_proof_but_a_link_into_it_is():
    """A thick link's contact is a float distance against its radius: flush (computed clearance
    exactly 0) is within that distance's rounding, so neither free nor colliding is proved (the
    an adversarial case had a computed -7.9e-14 m that was +2.6e-13 m exactly); 1e-6 m into
    the wall is a collision."""
    scenario = load_scenario(HERE / "adversarial" / "thick_link_hair_gap_2r.yaml")
    scene = scenario.scene
    wall = scene.obstacles[0]
    answers = {}
    for into in (0.0, 1e-6):
        flush = wall.__class__(tuple((x, 0.05 - into if y < 0.1 else y) for x, y in wall.shell), wall.holes, wall.name)
        touching = Scene(scene.arm, (flush,) + scene.obstacles[1:])
        assert _start_clearance(touching, scenario.query.start) == pytest.approx(-into, abs=1e-15)
        result = FibrationPlanner(touching).plan(scenario.query, time_budget=0.5)
        answers[into] = (result.status, result.certificate.reason if result.certificate else result.unknown_reason)
    assert answers[0.0] == (Status.UNKNOWN, Reason.START_IN_NEAR_CONTACT)
    assert answers[1e-6] == (Status.INFEASIBLE, Reason.START_IN_COLLISION)


@pytest.mark.parametrize("gap", GAPS)
@pytest.mark.parametrize("n, limits", [(2, "none"), (3, "most"), (4, "none"), (5, "most")],
                         ids=["2r", "3r_limits", "4r", "5r_limits"])
def test_near_contact_starts_are_answered_like_the_start_moved_away(n, limits, gap):
    """Never wrong, and solved whenever the same scene with the post 1e-3 farther is solved."""
    for near, far, motion in _scenes(n, gap, limits, 2, first_seed=100 * n + int(-math.log10(gap))):
        assert check_trajectory(near.scene, near.query, motion)
        answers = {}
        for case in (near, far):
            result = FibrationPlanner(case.scene).plan(case.query, time_budget=1.0)
            assert result.status is not Status.INFEASIBLE, (result.certificate, harness.scenario_yaml(case))
            if result.status is Status.FEASIBLE:
                assert harness.check_feasible(case, result) is None, harness.scenario_yaml(case)
            answers[case is near] = result.status
        if answers[False] is Status.FEASIBLE:
            assert answers[True] is Status.FEASIBLE, harness.scenario_yaml(near)


def _random_near_contact(seed: int, n: int, gap: float):
    """A random scene (no witness) with a post ``gap`` from the start arm, or None."""
    scenario = harness.random_scene(seed, n)
    if scenario is None:
        return None
    rng = np.random.default_rng(seed)
    lengths = np.asarray(scenario.scene.arm.link_lengths)
    points = joint_positions(lengths, np.asarray(scenario.query.start))
    k = int(rng.integers(n))
    along = (points[k + 1] - points[k]) / lengths[k]
    side = rng.choice([-1.0, 1.0])
    size = rng.uniform(0.05, 0.2)
    centre = points[k] + rng.uniform(0.3, 0.9) * lengths[k] * along + side * np.array([-along[1], along[0]]) * (
        size + scenario.scene.arm.link_radius + gap)
    scene = Scene(scenario.scene.arm, scenario.scene.obstacles + (Circle(tuple(map(float, centre)), float(size)),))
    clearance = _start_clearance(scene, scenario.query.start)
    if not 0.5 * gap <= clearance <= gap * (1 + 1e-6):
        return None
    return Scenario(f"{scenario.name}_contact_{gap:g}", scene, scenario.query)


@pytest.mark.parametrize("gap", [1e-9, 1e-6])
@pytest.mark.parametrize("n", [2, 3])
def test_random_near_contact_answers_survive_the_referees(n, gap):
    """No witness here: a feasible answer is checked point by point and motion by motion, a
    proof must agree with the grid oracle over the whole configuration space."""
    checked, seed = 0, 10 * n
    while checked < 3:
        scenario = _random_near_contact(seed, n, gap)
        seed += 1
        if scenario is None:
            continue
        checked += 1
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=1.0)
        if result.status is Status.FEASIBLE:
            assert harness.check_feasible(scenario, result) is None, harness.scenario_yaml(scenario)
        elif result.status is Status.INFEASIBLE:
            verdict = harness.box_oracle(scenario, 160 if n == 2 else 64)
            assert verdict == "infeasible", (result.certificate, harness.scenario_yaml(scenario))


VERTEX_ON_LINK = sorted((HERE / "adversarial" / "thick_rounding").glob("vertex_on_link_*.yaml"))


def _vertex_on_link(seed: int):
    """A triangle with a vertex on a link of the start at its float coordinates, the goal at the
    start's own tip: the clearance is 0 up to rounding, where only "unknown" or "collides" is
    safe to say (test/adversarial/thick_rounding/'s two vertex reproducers are of this kind)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    lengths = tuple(rng.uniform(0.3, 60.0, n) if seed % 2 else rng.uniform(0.4, 1.0, n))
    start = rng.uniform(-math.pi, math.pi, n)
    points = joint_positions(lengths, start)
    link = int(rng.integers(n))
    vertex = points[link] + rng.uniform(0.05, 0.95) * (points[link + 1] - points[link])
    along = points[link + 1] - points[link]
    away = np.array([-along[1], along[0]]) * rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.3)
    triangle = [vertex.tolist(), (vertex + away - 0.2 * along).tolist(), (vertex + away + 0.2 * along).tolist()]
    data = {"robot": {"link_lengths": list(lengths), "link_radius": 0.0},
            "obstacles": [{"polygon": triangle}], "start": start.tolist(),
            "goal": points[-1].tolist(), "goal_tolerance": 0.02 * sum(lengths)}
    return parse_scenario(data)


@pytest.mark.parametrize("path", VERTEX_ON_LINK, ids=lambda p: p.stem)
def test_a_start_within_rounding_of_contact_is_not_called_free(path):
    scenario = load_scenario(path)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.5)
    assert result.status is not Status.FEASIBLE or check_trajectory(
        scenario.scene, scenario.query, result.trajectory.positions).ok, result.message


def test_generated_vertices_on_links_get_no_answer_the_referees_reject():
    counts = {}
    for seed in range(60):
        scenario = _vertex_on_link(seed)
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
        verdict = configuration_verdict(scenario.scene, scenario.query.start)
        counts[(verdict, result.status.value)] = counts.get((verdict, result.status.value), 0) + 1
        if result.status is Status.FEASIBLE:
            assert check_trajectory(scenario.scene, scenario.query, result.trajectory.positions).ok, (seed, result.message)
        if result.status is Status.INFEASIBLE:
            assert verdict != "free", (seed, result.message)
    # the attack must land: most starts are within rounding of the vertex or on it
    assert sum(v for (verdict, _), v in counts.items() if verdict != "free") >= 30, counts


def test_a_gap_below_the_distance_rounding_of_far_coordinates_is_not_called_free():
    # link 1 lies on y = 0 (q = 0 is exact), 1e-13 m below an edge whose ends lie 1e4 m out: a
    # float distance beside such an edge is off by up to ~1e-11 m, so the gap proves nothing
    from fibration_ros.core.scene import Arm, PolygonObstacle, Query
    wall = PolygonObstacle(((-1e4, 1e-13), (1e4, 1e-13), (0.0, 1e4)))
    scene = Scene(Arm((1.0, 0.8)), (wall,))
    result = FibrationPlanner(scene).plan(Query((0.0, 0.0), (0.0, -1.5), 0.05), time_budget=0.3)
    assert result.status is Status.UNKNOWN and result.unknown_reason is Reason.START_IN_NEAR_CONTACT, result.message
    # a millimetre is far beyond it: the same query is answered
    wall = PolygonObstacle(((-1e4, 1e-3), (1e4, 1e-3), (0.0, 1e4)))
    result = FibrationPlanner(Scene(Arm((1.0, 0.8)), (wall,))).plan(Query((0.0, 0.0), (0.0, -1.5), 0.05),
                                                                    time_budget=1.0)
    assert result.status is Status.FEASIBLE, result.message


def _exact_excess(scene: Scene, start) -> "Fraction":
    """Exact rational d^2 - (R + r)^2 of link 2's tip (1, 0) for the round-4 thick-link scenes
    (q = 0: float joint positions exact; the obstacle's nearest point is the tip's): <= 0 the
    start collides, > 0 it is free."""
    from fractions import Fraction
    assert list(start) == [0.0, 0.0] and list(scene.arm.link_lengths) == [0.5, 0.5]
    r = Fraction(scene.arm.link_radius)
    (obstacle,) = scene.obstacles
    if isinstance(obstacle, Circle):
        cx, cy = map(Fraction, obstacle.center)
        return (cx - 1) ** 2 + cy ** 2 - (Fraction(obstacle.radius) + r) ** 2
    ring = [tuple(map(Fraction, p)) for p in obstacle.shell]
    best = None
    for (ax, ay), (bx, by) in zip(ring, ring[1:] + ring[:1]):
        t = min(Fraction(1), max(Fraction(0), ((1 - ax) * (bx - ax) - ay * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2)))
        d2 = (1 - ax - t * (bx - ax)) ** 2 + (-ay - t * (by - ay)) ** 2
        best = d2 if best is None else min(best, d2)
    return best - r * r


def _thick_tip_beside_a_far_feature(rng) -> Scenario:
    """A thick 2R arm along the x axis, its tip a few 1e-12 m to 1e-10 m from the link radius of a
    huge triangle's long edge or a huge circle (1e3-1e4 m coordinates: the float distance is off
    by ~1e-12 m there)."""
    from fibration_ros.core.scene import Arm, PolygonObstacle, Query
    r = 0.01
    angle = rng.uniform(-0.5, 0.5)
    normal = np.array([math.cos(angle), math.sin(angle)])
    tangent = np.array([-normal[1], normal[0]])
    gap = rng.choice([-1, 1]) * 10 ** rng.uniform(-12.5, -10)
    near = np.array([1.0, 0.0]) + (r + gap) * normal
    if rng.random() < 0.5:
        far = rng.uniform(1000, 9000)
        shell = tuple(tuple(map(float, v)) for v in (near + far * tangent, near - far * tangent, near + 3000 * normal))
        obstacle = PolygonObstacle(shell)
    else:
        radius = rng.uniform(1000, 9000)
        obstacle = Circle(tuple(map(float, near + radius * normal)), float(radius))
    return Scenario("thick_far_feature", Scene(Arm((0.5, 0.5), link_radius=r), (obstacle,)),
                    Query((0.0, 0.0), (0.97, 0.0), 0.05))


@pytest.mark.parametrize("path", sorted((HERE / "adversarial" / "thick_rounding").glob("thick_*.yaml")), ids=lambda p: p.stem)
def test_thick_link_rounding_reproducers_get_no_answer_exact_arithmetic_rejects(path):
    scenario = load_scenario(path)
    excess = _exact_excess(scenario.scene, scenario.query.start)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.5)
    assert not (result.status is Status.FEASIBLE and excess <= 0), result.message
    assert not (result.status is Status.INFEASIBLE and excess > 0), result.message


def test_generated_thick_links_beside_far_features_get_no_answer_exact_arithmetic_rejects():
    rng = np.random.default_rng(11)
    answered = collections.Counter()
    for _ in range(80):
        scenario = _thick_tip_beside_a_far_feature(rng)
        excess = _exact_excess(scenario.scene, scenario.query.start)
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.3)
        answered[(excess > 0, result.status.value)] += 1
        assert not (result.status is Status.FEASIBLE and excess <= 0), result.message
        assert not (result.status is Status.INFEASIBLE and excess > 0), result.message
    # both sides of the radius drawn, and gaps beyond the rounding answered, not all unknown
    assert answered[(True, "feasible")] and answered[(False, "infeasible")], answered


def test_a_vertex_on_a_joints_float_position_is_no_proof_either_way():
    """A triangle whose vertex is exactly a joint's float position, opening away from both links
    there: the float arm only touches it, and the true arm lies up to the positions' rounding
    off, free or inside (test/adversarial/float_touch/: 5e-18 m free, once answered start_in_collision)."""
    from fibration_ros.core.scene import Arm, PolygonObstacle, Query
    rng = np.random.default_rng(21)
    for _ in range(40):
        n = int(rng.integers(2, 4))
        lengths = tuple(rng.uniform(0.3, 1.0, n))
        start = rng.uniform(-math.pi, math.pi, n)
        points = joint_positions(lengths, start)
        k = int(rng.integers(1, n))
        joint = points[k]
        # open the triangle away from both links at the joint: along the bisector of the outside
        back, ahead = points[k - 1] - joint, points[k + 1] - joint
        outside = -(back / np.linalg.norm(back) + ahead / np.linalg.norm(ahead))
        if np.linalg.norm(outside) < 0.2:
            continue
        outside /= np.linalg.norm(outside)
        side = np.array([-outside[1], outside[0]])
        shell = (tuple(map(float, joint)), tuple(map(float, joint + 0.2 * outside + 0.02 * side)),
                 tuple(map(float, joint + 0.2 * outside - 0.02 * side)))
        scene = Scene(Arm(lengths), (PolygonObstacle(shell),))
        result = FibrationPlanner(scene).plan(Query(tuple(start), tuple(points[-1]), 0.01), time_budget=0.3)
        assert result.status is Status.UNKNOWN and result.unknown_reason is Reason.START_IN_NEAR_CONTACT, result.message


@pytest.mark.parametrize("path", sorted((HERE / "adversarial" / "float_touch").glob("float_touch_*.yaml")), ids=lambda p: p.stem)
def test_float_touch_reproducers_are_not_called_colliding(path):
    # the true arm is free (60-digit positions, in the file's description): no collision proof
    scenario = load_scenario(path)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.5)
    assert result.status is not Status.INFEASIBLE, result.message
    if result.status is Status.FEASIBLE:
        assert check_trajectory(scenario.scene, scenario.query, result.trajectory.positions).ok
