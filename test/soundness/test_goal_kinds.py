"""Tip-pose and joint-configuration goals: the scenario format, the CLI, the proofs and the
answers, held against the shared target scenes and the independent whole-torus oracle
(test/oracles/torus_oracle.py ``decide_goal``: is the goal set in the start's component?)."""
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario, parse_scenario
from fibration_ros.core.scene import Arm, Circle, Query, Scene, SceneError
from fibration_ros.planner import FibrationPlanner
from fibration_ros.stages import goal_certificates
from fibration_ros.tools import cli
from oracles.goal_cases import FAMILIES, goal_case
from oracles.independent_checker import Clearance
from oracles.torus_oracle import decide_goal
from repo_paths import REPO, TARGETS

GOAL_TARGETS = sorted(TARGETS.glob("goal_*.yaml"))
HERE = Path(__file__).resolve().parent
OWN_SCENES = sorted((HERE / "scenes_goals").glob("*.yaml")) + sorted(REPO.glob("config/*_goal_*scenario.yaml"))
ORACLE_CELLS = 112
BUDGET = 4.0


def _check_answer(scenario, result):
    """A feasible answer ends inside the goal's own tolerances (tested here from the angles, not
    with the planner's code) and every joint motion is free (the independent clearance on the
    densified points); an infeasible one names the goal kind."""
    arm, query = scenario.scene.arm, scenario.query
    if result.status is Status.FEASIBLE:
        positions = result.trajectory.positions
        np.testing.assert_allclose(positions[0], query.start, atol=1e-9)
        end = positions[-1]
        if query.kind == "joints":
            delta = (end - np.asarray(query.goal_joints) + math.pi) % (2 * math.pi) - math.pi
            assert np.abs(delta).max() <= query.goal_joint_tolerance
        else:
            phi = np.cumsum(end)
            tip = np.array([(np.asarray(arm.link_lengths) * np.cos(phi)).sum(),
                            (np.asarray(arm.link_lengths) * np.sin(phi)).sum()])
            assert np.linalg.norm(tip - np.asarray(query.goal)) <= query.goal_tolerance
            if query.kind == "pose":
                assert abs((phi[-1] - query.goal_theta + math.pi) % (2 * math.pi) - math.pi) \
                    <= query.goal_orientation_tolerance
        assert (Clearance(scenario.scene).of(positions) > 0).all()
    if result.status is Status.INFEASIBLE:
        assert result.certificate.evidence["goal_kind"] == query.kind
        assert result.certificate.reason.is_proof


# ---- the format ------------------------------------------------------------------------------

def _data(**goal):
    return {"robot": {"link_lengths": [1.0, 1.0, 0.6]}, "start": [0.3, 1.2, 0.5], **goal}


def test_point_queries_are_unchanged():
    query = Query((0.3, 1.2, 0.5), (-1.6, -1.0), 0.03)
    assert query.kind == "point" and query.goal_tolerance == 0.03
    assert parse_scenario(_data(goal=[-1.6, -1.0])).query == Query((0.3, 1.2, 0.5), (-1.6, -1.0))


def test_the_scenario_format_reads_each_kind():
    pose = parse_scenario(_data(goal={"x": 1.0, "y": 0.5, "theta": 0.3}, goal_tolerance=0.01,
                                goal_orientation_tolerance=0.05)).query
    assert (pose.kind, pose.goal, pose.goal_theta, pose.goal_tolerance, pose.goal_orientation_tolerance) == \
        ("pose", (1.0, 0.5), 0.3, 0.01, 0.05)
    joints = parse_scenario(_data(goal_joints=[0.1, 0.2, 0.3], goal_joint_tolerance=0.02)).query
    assert (joints.kind, joints.goal_joints, joints.goal_joint_tolerance, joints.goal) == \
        ("joints", (0.1, 0.2, 0.3), 0.02, None)


@pytest.mark.parametrize("data, message", [
    (_data(goal=[1, 0], goal_joints=[0, 0, 0]), "either 'goal'"),
    (_data(), "missing 'goal'"),
    (_data(goal={"x": 1, "y": 0}), "pose goal is {x: .., y: .., theta: ..}"),
    (_data(goal={"x": 1, "y": 0, "theta": "up"}), "goal theta must be a number"),
    (_data(goal_joints=[0, 0]), "goal_joints has 2 joint values but the arm has 3"),
    (_data(goal_joints=[0, 0, float("nan")]), "goal_joints[2] must be finite"),
    (_data(goal_joints=0.5), "goal_joints must be a list"),
    (_data(goal_joints=[0, 0, 0], goal_tolerance=0.1), "'goal_tolerance' applies to a tip goal"),
    (_data(goal=[1, 0], goal_joint_tolerance=0.1), "'goal_joint_tolerance' applies to 'goal_joints'"),
    (_data(goal=[1, 0], goal_orientation_tolerance=0.1), "applies to a pose goal"),
    (_data(goal={"x": 1, "y": 0, "theta": 0}, goal_orientation_tolerance=0), "must be positive"),
    (_data(goal_joints=[0, 0, 0], goal_joint_tolerance=-1), "goal_joint_tolerance must be positive"),
])
def test_bad_goals_are_refused_with_the_reason(data, message):
    with pytest.raises(SceneError) as error:
        scenario = parse_scenario(data)
        scenario.query.check_against(scenario.scene.arm)
    assert message in str(error.value)


def test_the_cli_sets_each_kind(capsys):
    scenario = str(TARGETS / "goal_pose_paper_3r.yaml")
    assert cli.main([scenario, "--json", "--goal-joints", "0.647953", "2.25802", "1.394082",
                     "--goal-joint-tolerance", "0.02", "--time-budget", "3"]) == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["goal"] == {"kind": "joints", "joints": [0.647953, 2.25802, 1.394082], "goal_joint_tolerance": 0.02}
    assert answer["status"] == "feasible"
    assert cli.main([scenario, "--json", "--goal-pose", "1.5", "0.8", "3.14159", "--goal-orientation-tolerance",
                     "0.05"]) == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["goal"]["kind"] == "pose" and answer["goal"]["goal_orientation_tolerance"] == 0.05
    assert cli.main([scenario, "--goal-joints", "1", "2", "3", "--goal-tolerance", "0.1"]) == 2
    assert "does not apply to a joints goal" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        cli.main([scenario, "--goal", "1", "0", "--goal-joints", "1", "2", "3"])
    assert exit_.value.code == 2 and "not allowed with" in capsys.readouterr().err


# ---- the shared targets and the repository's own scenes ---------------------------------------

@pytest.mark.parametrize("path", GOAL_TARGETS + OWN_SCENES, ids=lambda p: p.stem)
def test_the_goal_scenes_get_their_proved_answers(path):
    scenario = load_scenario(path)
    assert scenario.query.kind in ("pose", "joints") and scenario.expect
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=BUDGET)
    assert result.status.value == scenario.expect, result.message
    _check_answer(scenario, result)
    if result.status is Status.INFEASIBLE:
        assert f"{scenario.query.kind} goal" in result.message


def test_there_are_own_scenes_of_each_kind_and_answer():
    kinds = {(load_scenario(p).query.kind, load_scenario(p).expect) for p in OWN_SCENES}
    assert kinds == {("pose", "feasible"), ("pose", "infeasible"), ("joints", "feasible"), ("joints", "infeasible")}


# ---- the rules themselves ----------------------------------------------------------------------

def test_a_joint_goal_outside_the_limits_or_colliding_is_infeasible_at_once():
    arm = Arm((1.0, 1.0, 0.6), joint_limits=((-1.0, 1.0), None, None))
    scene = Scene(arm, (Circle((1.5, 0.0), 0.3),))
    planner = FibrationPlanner(scene)
    outside = planner.plan(Query.joints((0.5, 1.0, 0.0), (1.02, 0.0, 0.0), 0.01))
    assert outside.certificate.reason is Reason.GOAL_OUTSIDE_LIMITS and outside.certificate.stage == 0
    # within the tolerance of the limit: not refused
    assert planner.plan(Query.joints((0.5, 1.0, 0.0), (1.005, 0.2, 0.0), 0.01)).status is not Status.INFEASIBLE
    colliding = planner.plan(Query.joints((0.5, 1.0, 0.0), (0.0, 0.0, 0.0), 0.01))
    assert colliding.certificate.reason is Reason.GOAL_IN_COLLISION
    # a goal configuration just touching the obstacle, whose box reaches out of it: not proved
    touching = Query.joints((0.5, 1.0, 0.0), (0.0, 0.0, 0.0), 0.01)
    grazed = Scene(arm, (Circle((2.6 + 0.3 - 1e-4, 0.0), 0.3),))
    assert goal_certificates.joints_in_collision(grazed, touching) is None


def test_a_pose_whose_last_link_must_enter_an_obstacle_is_infeasible():
    scene = Scene(Arm((1.0, 1.0, 0.6)), (Circle((1.0, 0.0), 0.2),))
    # the tip at (1.5, 0), the last link pointing +x: it runs from (0.9, 0) through the circle
    blocked = FibrationPlanner(scene).plan(Query.pose((1.0, 1.0, 0.5), 1.5, 0.0, 0.0, 0.02, 0.02))
    assert blocked.certificate.reason is Reason.GOAL_LAST_LINK_BLOCKED and blocked.certificate.stage == 3
    # pointing down the link comes from above: free, and answered
    free = FibrationPlanner(scene).plan(Query.pose((1.0, 1.0, 0.5), 1.5, 0.0, -math.pi / 2, 0.02, 0.02))
    assert free.status is Status.FEASIBLE
    _check_answer(replace(load_scenario(GOAL_TARGETS[0]), scene=scene,
                          query=Query.pose((1.0, 1.0, 0.5), 1.5, 0.0, -math.pi / 2, 0.02, 0.02)), free)


def test_a_pose_whose_wrist_is_out_of_reach_is_proved_on_the_wrist():
    scene = Scene(Arm((1.0, 1.0, 0.6)), ())
    result = FibrationPlanner(scene).plan(Query.pose((0.0, 0.0, 0.0), 2.5, 0.0, math.pi, 0.02, 0.02))
    assert result.certificate.reason is Reason.GOAL_BEYOND_REACH
    assert result.certificate.evidence["applied_to"] == "wrist"
    # the same tip point with the last link along the ray: reached
    assert FibrationPlanner(scene).plan(Query.pose((0.0, 0.0, 0.0), 2.5, 0.0, 0.0, 0.02, 0.02)).status \
        is Status.FEASIBLE


# ---- against the oracle --------------------------------------------------------------------------

def _cases(kind, **variant):
    cases = []
    for family in FAMILIES:
        found, seed = 0, 0
        while found < 3 and seed < 40:
            case = goal_case(kind, family, seed, **variant)
            seed += 1
            if case is not None:
                cases.append(case)
                found += 1
    return cases


@pytest.mark.parametrize("kind, variant", [("joints", {}), ("joints", {"near": True}),
                                           ("pose", {}), ("pose", {"flip": True})],
                         ids=["joints", "joints_near", "pose", "pose_flipped"])
def test_the_planner_never_contradicts_the_oracle_on_goal_kinds(kind, variant):
    """Goals in another component (caged links, trapped arms) are proved infeasible or left
    unknown, never answered feasible; goals the oracle reaches are answered feasible (never
    infeasible)."""
    decided = {"feasible": 0, "infeasible": 0}
    answered = {"feasible": 0, "infeasible": 0}
    for case in _cases(kind, **variant):
        oracle = decide_goal(case, ORACLE_CELLS)
        result = FibrationPlanner(case.scene).plan(case.query, time_budget=BUDGET)
        _check_answer(case, result)
        if oracle is None:
            continue
        decided[oracle] += 1
        wrong = "infeasible" if oracle == "feasible" else "feasible"
        assert result.status.value != wrong, (case.name, oracle, result.message)
        answered[oracle] += result.status.value == oracle
    assert decided["feasible"] + decided["infeasible"] >= 6, decided
    # what the oracle reaches, the planner reaches (these scenes are easy once decided)
    assert answered["feasible"] == decided["feasible"], (answered, decided)


def test_pose_goals_infeasible_only_because_of_the_orientation():
    """Poses whose tip point the planner reaches as a point goal, proved infeasible as poses, and
    the oracle agrees: the repository's blocked-last-link scene and flipped generated poses."""
    own = load_scenario(HERE / "scenes_goals" / "pose_last_link_blocked_3r.yaml")
    shown = 0
    for case in [own] + _cases("pose", flip=True):
        pose = FibrationPlanner(case.scene).plan(case.query, time_budget=BUDGET)
        if pose.status is not Status.INFEASIBLE:
            continue
        point = FibrationPlanner(case.scene).plan(Query(case.query.start, case.query.goal, case.query.goal_tolerance),
                                                  time_budget=BUDGET)
        if point.status is Status.FEASIBLE:
            shown += 1
            assert decide_goal(case, ORACLE_CELLS) in ("infeasible", None)
    assert shown >= 1


def test_the_component_rules_never_fire_on_goals_the_oracle_reaches():
    """The joint goal's stage rules, called on every stage of the chain directly (not behind the
    cheaper rules that usually prove first), on goals the oracle reaches: none claims."""
    checked = 0
    for case in _cases("joints", near=True) + _cases("joints"):
        if decide_goal(case, ORACLE_CELLS) != "feasible":
            continue
        planner = FibrationPlanner(case.scene)
        stages = planner.stage_workspaces(case.query.start)
        occupancy = planner.stages.base_occupancy(planner.resolution.base_grid, {"stage_link_checks": 0})
        start_cell = occupancy.cell_of(*case.query.start[:2])
        assert goal_certificates.joints_base_component(occupancy, start_cell, case.query, {}) is None
        for stage in stages[2:]:
            assert goal_certificates.joints_fiber_component(case.scene.arm, case.query, stage, {}) is None
        checked += 1
    assert checked >= 3


def test_the_component_rule_proves_a_goal_in_another_component_of_the_torus():
    """The shared target: caged_link3's arm asked for a configuration the oracle puts outside
    the start's component; the stage-3 component rule alone proves it too."""
    case = load_scenario(TARGETS / "goal_joints_other_component_3r.yaml")
    planner = FibrationPlanner(case.scene)
    stages = planner.stage_workspaces(case.query.start)
    claims = [goal_certificates.joints_fiber_component(case.scene.arm, case.query, stage, {}) for stage in stages[2:]]
    occupancy = planner.stages.base_occupancy(planner.resolution.base_grid, {"stage_link_checks": 0})
    claims.append(goal_certificates.joints_base_component(occupancy, occupancy.cell_of(*case.query.start[:2]),
                                                          case.query, {}))
    assert any(c is not None and c.reason is Reason.GOAL_IN_OTHER_COMPONENT for c in claims)
