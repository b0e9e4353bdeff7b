import numpy as np
import pytest

from fibration_ros.core.densify import densify
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query, Scene, SceneError

from oracles.independent_checker import check_trajectory

SCENARIOS = "../shared/scenarios"
BENCH_SCENES = "test/benchmarks/scenes"

# these tests are about the answers, not how fast they come (a loaded machine takes seconds)
ANSWER_BUDGET = 30.0


@pytest.fixture(scope="module")
def paper_5r():
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    return scenario, FibrationPlanner(scenario.scene)


def test_warm_queries_reuse_the_stages(paper_5r):
    scenario, planner = paper_5r
    cold = planner.plan(scenario.query, time_budget=ANSWER_BUDGET)
    # the cold query answers as soon as its search does, so it may stop before any lift (the
    # compiled search answers paper_5r before the base stage); the chain is built here as a
    # proof attempt would build it
    assert cold.status is Status.FEASIBLE
    assert len(planner.stage_workspaces(scenario.query.start)) == 5
    # a new goal, and a start moved a little within the same base component: no stage work
    moved = Query(tuple(np.array(scenario.query.start) + 0.01), (-1.5, 1.0), 0.02)
    warm = planner.plan(moved, time_budget=ANSWER_BUDGET)
    assert warm.status is Status.FEASIBLE
    assert "base_stage" not in warm.stats["time_s"] and not any(k.startswith("lift_") for k in warm.stats["time_s"])
    assert warm.stats["stage_link_checks"] == 0


def test_stage_workspaces_grow_and_contain_the_start_arm(paper_5r):
    scenario, planner = paper_5r
    stages = planner.stage_workspaces(scenario.query.start)
    assert [s.stage for s in stages] == [1, 2, 3, 4, 5]
    from fibration_ros.core.kinematics import joint_positions
    points = joint_positions(scenario.scene.arm.link_lengths, np.array(scenario.query.start))
    for stage in stages:
        assert stage.distance_to(points[stage.stage]) == 0.0
        assert stage.centers.shape == (stage.cell_count, 2) and stage.branch.shape == (stage.cell_count,)
    assert stages[1].cell_count < stages[4].cell_count


def test_trajectory_timing_respects_the_velocity_limit(paper_5r):
    """Within the velocity limit at the points, between them (as a controller interpolates
    them) and on average over every interval; at rest at both ends."""
    from oracles.independent_checker import interpolation_extremes
    scenario, planner = paper_5r
    trajectory = planner.plan(scenario.query, time_budget=ANSWER_BUDGET, max_joint_velocity=0.5).trajectory
    t, q, v, a = trajectory.time_from_start, trajectory.positions, trajectory.velocities, trajectory.accelerations
    speed = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]
    assert speed.max() <= 0.5 + 1e-9 and np.abs(v).max() <= 0.5
    assert interpolation_extremes(t, q, v, a)["velocity"].max() <= 0.5
    assert (trajectory.velocities[-1] == 0).all() and (trajectory.velocities[0] == 0).all()


def test_unknown_reports_what_was_tried():
    scenario = load_scenario(f"{SCENARIOS}/slot_wide_5r.yaml")
    # 2 ms: less than any search for this scene takes, since its straight motion is blocked
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=0.002)
    assert result.status is Status.UNKNOWN and result.unknown_reason is Reason.TIMEOUT
    assert result.tried and result.message.startswith("unknown")
    assert result.trajectory is None and result.certificate is None


def test_start_in_collision_is_a_named_reason():
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    result = FibrationPlanner(scenario.scene).plan(Query((1.57, 0.0, 0.0), (1.0, 1.0)))
    assert result.status is Status.INFEASIBLE and result.certificate.reason is Reason.START_IN_COLLISION


def test_bad_resolution_and_query_raise_scene_errors():
    with pytest.raises(SceneError, match="base_grid"):
        Resolution(base_grid=4)
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    with pytest.raises(SceneError, match="start has 2"):
        FibrationPlanner(scenario.scene).plan(Query((0.0, 0.0), (1.0, 1.0)))


def test_a_pinned_link_1_is_proved_before_any_stage_is_built():
    """caged_base_5r: link 1's arc alone (one row of the base grid) proves stage 1, before the
    goal draw, the occupancy or any workspace lattice."""
    scenario = load_scenario(f"{SCENARIOS}/caged_base_5r.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query)
    assert result.status is Status.INFEASIBLE and result.certificate.stage == 1
    assert result.certificate.evidence["stage_link1_arc_cells"] < Resolution().base_grid / 4
    assert not {"base_occupancy", "base_stage"} & set(result.stats["time_s"])
    assert "search" not in result.stats


def test_the_base_components_cells_prove_stage_2_before_its_workspaces_exist():
    """caged_03r_602: links 1-2 caged together; the base component's tips as disks prove it."""
    scenario = load_scenario(f"{BENCH_SCENES}/caged_03r_602.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query)
    assert result.status is Status.INFEASIBLE and result.certificate.stage == 2, result.message
    assert result.certificate.evidence["stage_component_cells"] > 0
    assert "base_occupancy" in result.stats["time_s"] and "base_stage" not in result.stats["time_s"]


def test_an_undecided_query_is_refined_where_uncertain_until_the_proof_holds():
    """caged_04r_612: the default sets let the caged arm's tip reach the goal, and the search
    cannot leave the start; refined where uncertain (depth 1, the base grid twice as fine),
    R_3R stays 2 m from the goal. The certificate and the stats say how deep it went."""
    scenario = load_scenario(f"{BENCH_SCENES}/caged_04r_612.yaml")
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=10.0)
    assert result.status is Status.INFEASIBLE, result.message
    evidence = result.certificate.evidence
    assert evidence["base_grid"] == 2 * Resolution().base_grid
    assert evidence["stage_refined_depth"] == evidence["refined_depth_allowed"] == 1
    assert sum(evidence["stage_split_by_depth"]) > 0
    assert "refine_depth_1" in result.stats["time_s"]
    passes = result.stats["refinement_passes"]
    assert passes[-1]["decided_at_stage"] == result.certificate.stage
    assert [s["depth"] for s in passes[-1]["stages"]][2:] == [1] * (result.certificate.stage - 2)


def test_a_start_closer_than_the_safety_margin_still_plans():
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    planner = FibrationPlanner(scenario.scene, safety_margin=0.2)   # the start is 0.15 m from a circle
    result = planner.plan(scenario.query)
    assert result.status is Status.FEASIBLE, result.message


def test_the_budget_also_bounds_building_the_stages():
    # its proof needs the lift of link 3 (no search answers first): 0.25 s at this resolution on
    # the development machine, the base occupancy alone 0.13 s. At base_grid 512 the whole proof
    # took 0.08 s here, and a faster CI machine finished it inside a 0.05 s budget.
    scenario = load_scenario("../shared/targets/caged_link3_3r.yaml")
    fine = Resolution(base_grid=2048, lattice_cell=0.005, fiber_samples=1024)
    result = FibrationPlanner(scenario.scene, fine).plan(scenario.query, time_budget=0.05)
    assert result.status is Status.UNKNOWN and result.unknown_reason is Reason.TIMEOUT
    # the base stage itself asks the deadline between its chunks of rows now: it stops inside
    # the base stage, or after it where a machine builds that in time
    assert ("time ran out building the base stage" in result.message
            or "time ran out after building R_1R..R_" in result.message)


@pytest.mark.parametrize("scale", [100.0, 1000.0])
def test_a_huge_arm_gets_a_lattice_its_memory_holds_and_the_same_proof(scale):
    # at the default 4 cm cell a 1000x caged_link3_3r needed a 1e5-cell-wide lattice (MemoryError),
    # 100x ran its base stage for minutes past a 2 s budget
    from fibration_ros.core.scene import Arm, Circle, Scene
    scenario = load_scenario("../shared/targets/caged_link3_3r.yaml")
    arm = scenario.scene.arm
    big = Scene(Arm(tuple(scale * v for v in arm.link_lengths), arm.joint_names),
                tuple(Circle((scale * o.center[0], scale * o.center[1]), scale * o.radius) for o in scenario.scene.obstacles))
    query = Query(scenario.query.start, tuple(scale * v for v in scenario.query.goal), scale * scenario.query.goal_tolerance)
    result = FibrationPlanner(big).plan(query, time_budget=3.0)
    assert result.status is Status.INFEASIBLE, result.message


def test_a_limited_joint_turns_the_long_way_round():
    """Joint 1 may not cross +-pi: the only way to the goal is 4.8 rad round the other side."""
    scenario = load_scenario("../shared/targets/limits_long_way_3r.yaml")
    arm = scenario.scene.arm
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=10.0)
    assert result.status is Status.FEASIBLE, result.message
    positions = result.trajectory.positions
    assert (positions >= arm.lower - 1e-12).all() and (positions <= arm.upper + 1e-12).all()
    assert positions[0, 0] - positions[:, 0].min() > 4.0     # joint 1 went down from 2.4, not across pi
    report = check_trajectory(scenario.scene, scenario.query, positions)
    assert report.ok, report.detail


def test_a_start_outside_its_limits_is_infeasible_naming_the_joint():
    scenario = load_scenario("../shared/targets/limits_long_way_3r.yaml")
    start = (2.4, 2.7, 0.2)    # joint2 is limited to [-2.5, 2.5]
    result = FibrationPlanner(scenario.scene).plan(Query(start, scenario.query.goal, 0.02))
    assert result.status is Status.INFEASIBLE
    assert result.certificate.reason is Reason.START_OUTSIDE_LIMITS
    assert result.certificate.evidence["joints"] == ["joint2"] and "joint2" in result.message


def test_goal_configurations_and_search_stay_inside_the_limits():
    """A box narrower than a turn on every joint: goal configurations, the repair's tree and the
    shortcut path all keep inside it, and limited angles are never wrapped."""
    from fibration_ros.search.answer_search import AnswerSearch
    from fibration_ros.core.scene import Arm, Scene, circle_obstacle
    from fibration_ros.core.verify import ArmChecker
    arm = Arm((1.0, 0.8, 0.6, 0.4), joint_limits=((-0.5, 3.5), (-2.0, 2.0), None, (-1.0, 1.0)))
    scene = Scene(arm, (circle_obstacle((0.0, 1.9), 0.3),))
    search = AnswerSearch(ArmChecker(scene, 0.002), (-1.2, -1.5), 0.02, np.array([3.3, 0.2, 0.1, 0.0]))
    path = search.direct() or search.grow(search.clock.now() + 10.0)
    assert path is not None
    found = search.sampler.found
    assert len(found) and (found[:, [0, 1, 3]] >= arm.lower[[0, 1, 3]]).all()
    assert (found[:, [0, 1, 3]] <= arm.upper[[0, 1, 3]]).all()
    nodes = search.repair.start_nodes
    assert ((nodes >= arm.lower) & (nodes <= arm.upper)).all()
    path = np.array(search.repair.shortcut(path))
    assert ((path >= arm.lower) & (path <= arm.upper)).all()
    query = Query((3.3, 0.2, 0.1, 0.0), (-1.2, -1.5), 0.02)
    report = check_trajectory(scene, query, densify(path, 0.05))
    assert report.ok, report.detail


def test_an_obstacle_change_after_a_refinement_pass_plans_as_a_fresh_planner():
    """The refinement passes' cached sub-cell rows follow an obstacle change (they are
    forgotten), so a planner that refined before answers as a new one does."""
    from fibration_ros.core.scene import Circle
    from oracles.hard_scenes import caged_last_links
    scenario = caged_last_links(4, 1, first_seed=6)[0]
    planner = FibrationPlanner(scenario.scene)
    first = planner.plan(scenario.query, time_budget=5.0)
    assert first.status is Status.INFEASIBLE and first.certificate.evidence["refined_depth_allowed"] == 1
    moved = scenario.scene.obstacles[:-1] + (Circle((-2.0, -2.0), 0.1),)   # the cage opened
    planner.update_obstacles(moved)
    fresh = FibrationPlanner(Scene(scenario.scene.arm, moved)).plan(scenario.query, time_budget=5.0)
    again = planner.plan(scenario.query, time_budget=5.0)
    assert again.status is fresh.status, (again.message, fresh.message)
