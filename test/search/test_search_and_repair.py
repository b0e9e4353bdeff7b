"""The reduced-space A* and the joint-space repair return certified, continuous paths."""

import numpy as np

from fibration_ros.core.kinematics import tip_position
from fibration_ros.core.densify import densify
from fibration_ros.search.rrt_connect import BidirectionalTree as JointSpaceRepair
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query
from fibration_ros.search.goal_sampler import goal_configurations
from fibration_ros.search.reduced_space import ReducedSpaceSearch, SearchSettings, WorkspaceDistance
from fibration_ros.core.geometry import ObstacleGeometry
from fibration_ros.core.verify import ArmChecker
from oracles.independent_checker import check_trajectory

SCENARIOS = "../shared/scenarios"


def test_goal_configurations_put_the_tip_on_the_goal_without_collision():
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    checker = ArmChecker(scenario.scene)
    goal = np.array(scenario.query.goal)
    targets = goal_configurations(checker, goal, 0.02, np.array(scenario.query.start), 8, np.random.default_rng(1))
    assert len(targets) == 8
    assert (np.linalg.norm(tip_position(scenario.scene.arm.link_lengths, targets) - goal, axis=1) < 0.005).all()
    assert (checker.link_clearances(targets) > 0).all()


def test_workspace_distance_goes_around_obstacles():
    scenario = load_scenario(f"{SCENARIOS}/slot_wide_5r.yaml")
    field = WorkspaceDistance(ObstacleGeometry(scenario.scene.obstacles, 0.05), np.array([2.1, 0.0]), 4.0, 0.05)
    behind_wall = field(np.array([[2.8, 0.0]]))[0]   # right of the box: must come round through the slot
    assert behind_wall > 2.0 and field(np.array([[2.1, 0.0]]))[0] < 0.1


def test_reduced_space_search_path_is_a_valid_trajectory():
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    checker = ArmChecker(scenario.scene)
    outcome = ReducedSpaceSearch(checker, SearchSettings()).run(
        np.array(scenario.query.start), np.array(scenario.query.goal), 0.02, np.zeros((0, 3)), 20.0)
    assert outcome.path is not None and outcome.nodes == len(outcome.tree[0]) > 1
    report = check_trajectory(scenario.scene, scenario.query, np.array(outcome.path))
    assert report.ok, report.detail


def test_repair_finds_a_path_and_shortcutting_keeps_it_valid():
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    query = Query(scenario.query.start, (3.0, 0.0), 0.02)   # the arm must swing under a box
    checker = ArmChecker(scenario.scene)
    start = np.array(query.start)
    rng = np.random.default_rng(0)
    targets = goal_configurations(checker, np.array(query.goal), 0.02, start, 16, rng)
    repair = JointSpaceRepair(checker, rng)
    path = repair.run((start[None], None), targets, 30.0)
    assert path is not None
    for candidate in (path, repair.shortcut(path)):
        # long straight motions are fine; densified, no joint steps by pi or more between points
        report = check_trajectory(scenario.scene, query, densify(candidate, 0.05))
        assert report.ok, report.detail
    def length(points):   # sum over motions of the largest joint change
        return np.abs(np.diff(np.array(points), axis=0)).max(axis=1).sum()
    assert length(repair.shortcut(path)) <= length(path) + 1e-9


def test_goal_draws_keep_finding_new_configurations_in_both_branches():
    """Each draw adds goal configurations not close to earlier ones (null-space walks and fresh
    seeds), every one with the tip on the goal, collision-free, in both det J branches."""
    from fibration_ros.search.goal_sampler import DISTINCT, GoalSampler
    from fibration_ros.core.joint_space import JointSpace
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    checker = ArmChecker(scenario.scene)
    space = JointSpace(scenario.scene.arm)
    goal = np.array(scenario.query.goal)
    sampler = GoalSampler(checker, space, goal, 0.02, np.array(scenario.query.start), np.random.default_rng(3))
    sizes = []
    for _ in range(4):
        sampler.draw(48)
        sizes.append(len(sampler.found))
    assert sizes[0] > 0 and all(b > a for a, b in zip(sizes, sizes[1:]))
    found = sampler.found
    assert (np.linalg.norm(tip_position(scenario.scene.arm.link_lengths, found) - goal, axis=1) < 0.005).all()
    assert (checker.link_clearances(found) > 0).all()
    gaps = np.abs(space.delta(found[:, None], found[None])).max(axis=2) + np.eye(len(found)) * 10
    assert gaps.min() >= DISTINCT
    assert sampler.branches["elbow_up"] > 0 and sampler.branches["elbow_down"] > 0


def test_a_shortcut_round_takes_every_certified_non_overlapping_shortcut():
    """A zig-zag of 40 motions in free space: one round certifies its random pairs together and
    applies all non-overlapping ones (each adds at most its two end points), so more than one
    lands;
    the result is shorter, made of certified motions, and ends where the path ended."""
    from fibration_ros.core.scene import Arm, Scene, circle_obstacle
    scene = Scene(Arm((1.0, 1.0, 1.0)), (circle_obstacle((10.0, 10.0), 0.1),))
    checker = ArmChecker(scene)
    along = np.linspace(0.0, 2.0, 41)
    path = np.stack([along, 0.3 * (np.arange(41) % 2), -0.2 * (np.arange(41) % 2)], axis=1)
    from fibration_ros.search.shortcut import PathShortcutter
    repair = PathShortcutter(checker, np.random.default_rng(0))
    shorter = repair._partial_shortcuts(path, 24)
    new_points = sum(not np.isclose(path, q).all(axis=1).any() for q in shorter)
    assert new_points >= 3   # one shortcut adds at most two
    def length(points):
        return np.abs(np.diff(points, axis=0)).max(axis=1).sum()
    assert length(shorter) < length(path) - 0.5
    assert checker.certify_motions(shorter[:-1], shorter[1:]).all()
    assert np.allclose(shorter[0], path[0]) and np.allclose(shorter[-1], path[-1])
