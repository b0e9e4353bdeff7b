"""No goal the format accepts makes plan() raise: what is derived from a goal (a joint goal's tip
relaxation, a pose goal's wrist) is held inside the bounds a Query keeps by a covering disk that
only grows the goal set (a weaker proof, never a stronger one), and an arm too long for the
certificates' margins is refused when it is read, with the user's own numbers.

The audit's reproducers (../shared/adversarial/crash_*.yaml) answer, and their feasible answers
pass the independent checker; generated inputs at and around each documented bound (tolerances,
coordinates, arm lengths, angles) answer without an exception (small budgets: no timing here)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from oracles.independent_checker import check_trajectory
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import (MAX_ARM_LENGTH, MAX_COORDINATE, MAX_JOINT_ANGLE, MAX_TOLERANCE, Arm, Query,
                                      Scene, SceneError, circle_obstacle)
from fibration_ros.planner import FibrationPlanner
from fibration_ros.stages import goal_certificates

from repo_paths import SHARED

ADVERSARIAL = SHARED / "adversarial"


def _checked(scene: Scene, query: Query, positions):
    """The independent checker's verdict, its sample spacing a ten-thousandth of the arm (the
    default 2 mm would take 1e8 samples along a 100 km arm; the advancement still bisects
    wherever the clearances need it)."""
    return check_trajectory(scene, query, positions, max_point_step=max(0.002, 1e-4 * scene.arm.total_length))


@pytest.mark.parametrize("name", ["crash_pose_tolerance_1e6", "crash_pose_wrist_beyond_1e4",
                                  "crash_joint_goal_long_arm"])
def test_the_audits_crashing_goals_answer_feasible(name):
    scenario = load_scenario(ADVERSARIAL / f"{name}.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=2.0)
    assert result.status is Status.FEASIBLE, result.message
    report = _checked(scenario.scene, scenario.query, result.trajectory.positions)
    assert report.ok, report.detail


def test_a_pose_wrist_past_the_bounds_is_covered_not_refused():
    """The wrist of a pose with tolerance 1e6 (allowed) and of a pose whose wrist lies 12 km out
    (beyond the coordinates' bound) becomes a covering query: a valid Query holding the wrist's
    disk wherever the proximal arm reaches."""
    for name in ("crash_pose_tolerance_1e6", "crash_pose_wrist_beyond_1e4"):
        scenario = load_scenario(ADVERSARIAL / f"{name}.yaml")
        wrist_scene, wrist = goal_certificates.wrist_problem(scenario.scene, scenario.query)
        assert wrist.goal_tolerance <= MAX_TOLERANCE and max(map(abs, wrist.goal)) <= MAX_COORDINATE


def test_arms_longer_than_the_bound_are_refused_with_their_numbers():
    """On arms longer than 5e5 m even a joint goal's tip tolerance capped at twice the arm's
    length passed the tolerances' bound; the arm itself is refused now, as it is read."""
    Arm((MAX_ARM_LENGTH / 2, MAX_ARM_LENGTH / 2))
    for lengths in [(3e5, 3e5), (MAX_ARM_LENGTH / 2, MAX_ARM_LENGTH / 2 * (1 + 1e-12))]:
        with pytest.raises(SceneError, match=rf"the arm is {sum(lengths):g} m long in all \(link_lengths "
                                             rf"\[{lengths[0]}, {lengths[1]}\]\), beyond 100000 m"):
            Arm(lengths)


def test_the_covering_query_holds_the_disk_wherever_the_arm_reaches():
    """Random disks (centres to 2e5 m, radii to 1e7 m) and reaches up to the arm bound: the
    covering query is valid, and every sampled point of the disk within the reach lies in its
    goal disk (exact distances, no rounding allowance)."""
    rng = np.random.default_rng(28)
    for _ in range(400):
        reach = float(10 ** rng.uniform(-3, 5))
        centre = rng.uniform(-1, 1, 2) * float(10 ** rng.uniform(-2, 5.3))
        radius = float(10 ** rng.uniform(-12, 7))
        query = Query.covering((0.0, 0.0), centre, radius, reach)
        assert query.goal_tolerance <= MAX_TOLERANCE and max(map(abs, query.goal)) <= MAX_COORDINATE
        angle = rng.uniform(0, 2 * math.pi, 200)
        points = centre + radius * np.sqrt(rng.uniform(0, 1, 200))[:, None] * np.stack([np.cos(angle), np.sin(angle)], 1)
        within = np.hypot(*points.T) <= reach
        distance = np.hypot(*(points[within] - np.asarray(query.goal)).T)
        assert (distance <= query.goal_tolerance).all()


def _bounded_inputs():
    """(scene, query) pairs at and just inside each documented bound."""
    below = lambda v: math.nextafter(v, 0.0)   # noqa: E731
    arm = Arm((1.0, 0.8, 0.6))
    post = (circle_obstacle((0.0, -1.9), 0.3),)
    start = (0.3, 0.4, 0.5)
    cases = []
    for tolerance in (1e-300, 1e-12, below(MAX_TOLERANCE), MAX_TOLERANCE):
        cases += [(Scene(arm, post), Query(start, (1.5, 0.5), tolerance)),
                  (Scene(arm, post), Query.pose(start, 1.5, 0.5, 1.2, tolerance, tolerance)),
                  (Scene(arm, post), Query.joints(start, (0.2, 0.3, 0.4), tolerance))]
    for edge in (MAX_COORDINATE, below(MAX_COORDINATE)):
        cases += [(Scene(arm, post), Query(start, (edge, -edge), 0.02)),
                  (Scene(arm, post), Query.pose(start, -edge, edge, MAX_JOINT_ANGLE, 1.0, 0.01))]
    for total in (MAX_ARM_LENGTH, below(MAX_ARM_LENGTH), 2 * MAX_COORDINATE):
        long_arm = Arm((0.5 * total, 0.3 * total, 0.2 * total))
        cases += [(Scene(long_arm), Query.joints(start, (0.0, 0.0, MAX_JOINT_ANGLE), MAX_TOLERANCE)),
                  (Scene(long_arm), Query.joints(start, (-MAX_JOINT_ANGLE, 0.0, 0.0), 1e-3)),
                  (Scene(long_arm, post), Query.pose(start, MAX_COORDINATE, 0.0, math.pi, MAX_TOLERANCE, 2.0)),
                  (Scene(long_arm), Query.pose(start, MAX_COORDINATE, 0.0, -MAX_JOINT_ANGLE, 1.0, 1e-300))]
    return cases


def test_inputs_at_every_bound_answer_without_raising():
    answered = {status: 0 for status in Status}
    for scene, query in _bounded_inputs():
        result = FibrationPlanner(scene).plan(query, time_budget=0.1)
        answered[result.status] += 1
        if result.status is Status.FEASIBLE:
            assert _checked(scene, query, result.trajectory.positions).ok, (scene, query)
    assert answered[Status.FEASIBLE] >= 10, answered


def test_just_past_each_bound_the_input_is_refused_with_its_own_number():
    above = lambda v: math.nextafter(v, math.inf)   # noqa: E731
    start = (0.3, 0.4, 0.5)
    refusals = [(lambda: Query(start, (1.0, 0.0), above(MAX_TOLERANCE)), "goal_tolerance .* got 1000000.0000000001"),
                (lambda: Query.pose(start, 1.0, 0.0, 0.0, 0.1, above(MAX_TOLERANCE)), "goal_orientation_tolerance"),
                (lambda: Query.joints(start, (0, 0, 0), above(MAX_TOLERANCE)), "goal_joint_tolerance"),
                (lambda: Query(start, (above(MAX_COORDINATE), 0.0), 0.1), "coordinate beyond 10000: \\(10000.000000000002"),
                (lambda: Query.pose(start, 1.0, 0.0, above(MAX_JOINT_ANGLE), 0.1, 0.1), "theta 100.00000000000001"),
                (lambda: Query.joints(start, (0, above(MAX_JOINT_ANGLE), 0), 0.1), "goal_joints go beyond 100"),
                (lambda: Arm((above(MAX_ARM_LENGTH), 1.0)), "the arm is 100001 m long")]
    for make, message in refusals:
        with pytest.raises(SceneError, match=message):
            make()
