"""No stale cache survives ``update_obstacles``: after an obstacle is added across the last
trajectory, a plan never returns a trajectory through it (checked by the independent checker
against the new scene); after the obstacle a proof rested on is removed, the proof is gone; and
putting it back brings the proof back."""
import numpy as np
import pytest

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, SceneError, circle_obstacle
from oracles.independent_checker import Clearance, check_trajectory

SCENARIOS = "../shared/scenarios"
# generous: the answers are what these tests are about (a loaded machine takes seconds on paper_5r)
BUDGET = 8.0


@pytest.mark.parametrize("path", [f"{SCENARIOS}/paper_3r.yaml", "config/paper_5r_scenario.yaml"])
def test_an_obstacle_added_across_the_path_is_never_crossed(path):
    scenario = load_scenario(path)
    query, arm = scenario.query, scenario.scene.arm
    planner = FibrationPlanner(scenario.scene)
    first = planner.plan(query, time_budget=BUDGET)
    assert first.status is Status.FEASIBLE
    old = first.trajectory.positions
    start_clearance = Clearance(scenario.scene).of(np.asarray(query.start)[None])[0]
    cut, crossed = 0, 0
    for fraction in (0.35, 0.5, 0.65):
        # an obstacle on a middle joint of the old path's configuration there, clear of the start
        q = old[int(fraction * (len(old) - 1))]
        points = joint_positions(np.asarray(arm.link_lengths), q[None])[0]
        for joint in range(len(points) - 2, 0, -1):
            obstacle = circle_obstacle(points[joint], 0.08, "cutting")
            start_points = joint_positions(np.asarray(arm.link_lengths), np.asarray(query.start)[None])[0]
            if np.linalg.norm(start_points - points[joint], axis=1).min() > 0.08 + start_clearance + 0.1:
                break
        else:
            continue
        scene = Scene(arm, scenario.scene.obstacles + (obstacle,))
        # the old trajectory does cross it: the plan below must not answer from anything stale
        assert Clearance(scene).of(old).min() < 0
        crossed += 1
        planner.update_obstacles(scene.obstacles)
        result = planner.plan(query, time_budget=BUDGET)
        if result.status is Status.FEASIBLE:
            report = check_trajectory(scene, query, result.trajectory.positions)
            assert report, report.detail
            cut += 1
        planner.update_obstacles(scenario.scene.obstacles)   # back to the original set for the next cut
    assert crossed >= 2 and cut >= 1


@pytest.mark.parametrize("path", [f"{SCENARIOS}/caged_base_5r.yaml", f"{SCENARIOS}/ring_goal_5r.yaml"])
def test_a_proof_does_not_survive_removing_its_obstacle(path):
    scenario = load_scenario(path)
    query = scenario.query
    planner = FibrationPlanner(scenario.scene)
    proved = planner.plan(query, time_budget=BUDGET)
    assert proved.status is Status.INFEASIBLE
    for index in range(len(scenario.scene.obstacles)):
        # without any one of the obstacles the proof may rest on, it must be made again or dropped
        rest = scenario.scene.obstacles[:index] + scenario.scene.obstacles[index + 1:]
        planner.update_obstacles(rest)
        fresh = FibrationPlanner(Scene(scenario.scene.arm, rest)).plan(query, time_budget=BUDGET)
        result = planner.plan(query, time_budget=BUDGET)
        if fresh.status is Status.FEASIBLE:   # then a proof would be false
            assert result.status is not Status.INFEASIBLE, result.message
        if result.status is Status.FEASIBLE:
            assert check_trajectory(Scene(scenario.scene.arm, rest), query, result.trajectory.positions)
    planner.update_obstacles(())
    result = planner.plan(query, time_budget=BUDGET)
    assert result.status is Status.FEASIBLE, result.message
    assert check_trajectory(Scene(scenario.scene.arm, ()), query, result.trajectory.positions)
    # and back: the proof returns with its obstacles
    planner.update_obstacles(scenario.scene.obstacles)
    again = planner.plan(query, time_budget=BUDGET)
    assert again.status is Status.INFEASIBLE
    assert again.certificate.reason == proved.certificate.reason


def test_bad_obstacles_are_refused_and_the_planner_stays_on_its_set():
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    planner = FibrationPlanner(scenario.scene)
    with pytest.raises(SceneError):
        planner.update_obstacles([{"circle": {"center": [1, 1], "radius": 0.1}}])
    assert planner.scene == scenario.scene
    result = planner.plan(scenario.query, time_budget=BUDGET)
    assert result.status is Status.FEASIBLE
    assert check_trajectory(scenario.scene, scenario.query, result.trajectory.positions)
