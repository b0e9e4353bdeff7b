"""Two-sided answers among occupancy-grid cells (planner/unknown_space): the shared map_server
scenes and their dense twins answered as labelled, every feasible trajectory held by the
independent checker against the cell squares themselves, every certificate saying which model
it holds for, the one-sided models, the 0.25 pitfall end to end, and grid updates."""
import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from fibration_ros.core.occupancy_grid import UnknownSpace, classify, occupancy_grid
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import PolygonObstacle, Scene
from fibration_ros.planner.unknown_space import UnknownSpacePlanner
from oracles.independent_checker import check_interpolated, check_trajectory
from oracles.occupancy_maps import squares_scene
from repo_paths import SHARED

MAPS = SHARED / "maps"
SHARED = ["occ_3r_022_feasible", "occ_3r_006_infeasible", "occ_3r_020_unknown"]
BUDGET = 2.0


def _plan(scenario, model=None, budget=BUDGET):
    occupancy = scenario.occupancy
    planner = UnknownSpacePlanner(scenario.scene, occupancy.cells(), model or occupancy.unknown_space)
    return planner, planner.plan(scenario.query, time_budget=budget)


def _label(name):
    return json.loads((MAPS / f"{name}.label.json").read_text())["label"]


@pytest.fixture(scope="module")
def coarse_cells():
    """Per shared scene: its 10 cm map's (occupied, unknown) squares for the referee."""
    cells = {}
    for name in SHARED:
        scenario = load_scenario(MAPS / f"{name}.yaml")
        grid, arm = scenario.occupancy.grid, scenario.scene.arm
        frame = (grid.resolution, (grid.origin_x, grid.origin_y, grid.origin_yaw))
        classes = scenario.occupancy.cells()
        cells[name] = (squares_scene(arm, classes.occupied, *frame),
                       squares_scene(arm, classes.occupied | classes.unknown, *frame))
    return cells


@pytest.mark.parametrize("dense", [False, True], ids=["10cm", "dense_1cm"])
@pytest.mark.parametrize("name", SHARED)
def test_the_shared_maps_are_answered_as_labelled(name, dense, coarse_cells):
    """The dense twins (600 x 600 cells of 1 cm, speckle beyond the reach) have the 10 cm map's
    cells within the reach, so the referee holds their trajectories against the 10 cm squares."""
    scenario = load_scenario(MAPS / f"{name}{'_dense' if dense else ''}.yaml")
    label = _label(name)
    _, result = _plan(scenario)
    occupied, blocked = coarse_cells[name]
    assert result.status.value == label, result.message
    space = result.stats["unknown_space"]
    assert space["model"] == "two_sided"
    if label == "feasible":
        assert space["holds_for"] == "any"
        assert check_trajectory(blocked, scenario.query, result.trajectory.positions), "meets an unknown cell"
        report = check_interpolated(blocked, scenario.query, *result.trajectory.motion())
        assert report.ok, f"its interpolation meets an unknown cell: {report.detail}"
    elif label == "infeasible":
        assert space["holds_for"] == "any" and result.certificate.evidence["unknown_cells"] == "free"
        assert "with every unknown cell free" in result.certificate.explanation
    else:
        assert result.unknown_reason is Reason.DEPENDS_ON_UNKNOWN_SPACE and space["holds_for"] is None
        obstacle_model = next(side for side in space["sides"] if side["unknown_cells"] == "obstacle")
        assert obstacle_model["status"] == "infeasible"   # with every unknown cell occupied: no motion
        motion = np.asarray(space["motion"]["positions"])
        assert check_trajectory(occupied, scenario.query, motion), "the motion through unknown space meets a cell"
        assert not check_trajectory(blocked, scenario.query, motion), "it does cross unknown cells"
        crossed = space["crossed"]
        assert crossed["cells"] > 0 and not crossed["leaves_grid"]
        classes = scenario.occupancy.cells()
        for c0, r0, c1, r1 in crossed["rectangles"]:
            assert classes.unknown[r0:r1, c0:c1].all()


def test_the_one_sided_models_say_which_model_they_hold_for(coarse_cells):
    scenario = load_scenario(MAPS / "occ_3r_020_unknown.yaml")
    _, as_obstacle = _plan(scenario, UnknownSpace.OBSTACLE)
    assert as_obstacle.status is Status.INFEASIBLE
    assert as_obstacle.stats["unknown_space"]["holds_for"] == "obstacle"
    assert "only with every unknown cell an obstacle" in as_obstacle.message
    _, as_free = _plan(scenario, UnknownSpace.FREE)
    assert as_free.status is Status.FEASIBLE and as_free.stats["unknown_space"]["holds_for"] == "free"
    assert as_free.stats["unknown_space"]["crossed"]["cells"] > 0 and "only with every unknown cell free" in \
        as_free.message
    assert check_trajectory(coarse_cells["occ_3r_020_unknown"][0], scenario.query, as_free.trajectory.positions)
    # a motion of the free model that crosses no unknown cell holds for every model
    feasible = load_scenario(MAPS / "occ_3r_022_feasible.yaml")
    _, clear = _plan(feasible, UnknownSpace.FREE)
    assert clear.status is Status.FEASIBLE and clear.stats["unknown_space"]["holds_for"] == "any"
    assert check_trajectory(coarse_cells["occ_3r_022_feasible"][1], feasible.query, clear.trajectory.positions)


def test_a_map_saved_with_free_thresh_0_25_plans_through_unseen_space_and_warns(tmp_path):
    for suffix in ("_map.pgm", ".yaml"):
        shutil.copy(MAPS / f"occ_3r_020_unknown{suffix}", tmp_path / f"occ_3r_020_unknown{suffix}")
    text = (MAPS / "occ_3r_020_unknown_map.yaml").read_text().replace("free_thresh: 0.196", "free_thresh: 0.25")
    (tmp_path / "occ_3r_020_unknown_map.yaml").write_text(text)
    scenario = load_scenario(tmp_path / "occ_3r_020_unknown.yaml")
    assert scenario.occupancy.warnings and "free_thresh 0.25" in scenario.occupancy.warnings[0]
    assert not scenario.occupancy.cells().unknown.any()   # every unseen cell read as free
    _, result = _plan(scenario)
    assert result.status is Status.FEASIBLE   # what map_server's reading makes of it


def test_a_grid_update_replans_among_the_new_cells():
    scenario = load_scenario(MAPS / "occ_3r_020_unknown.yaml")
    grid = scenario.occupancy.grid
    planner, first = _plan(scenario)
    assert first.unknown_reason is Reason.DEPENDS_ON_UNKNOWN_SPACE
    seen = np.where(grid.data < 0, 0, grid.data)   # the unseen cells observed free
    planner.update(cells=classify(occupancy_grid(grid.resolution, (grid.origin_x, grid.origin_y, grid.origin_yaw),
                                                 grid.width, grid.height, seen.reshape(-1))))
    assert planner.plan(scenario.query, time_budget=BUDGET).status is Status.FEASIBLE
    walled = np.where(grid.data < 0, 100, grid.data)   # ... or occupied
    planner.update(cells=classify(occupancy_grid(grid.resolution, (grid.origin_x, grid.origin_y, grid.origin_yaw),
                                                 grid.width, grid.height, walled.reshape(-1))))
    assert planner.plan(scenario.query, time_budget=BUDGET).status is Status.INFEASIBLE


def test_other_obstacles_apply_beside_the_grid():
    scenario = load_scenario(MAPS / "occ_3r_022_feasible.yaml")
    start = np.asarray(scenario.query.start)
    from fibration_ros.core.kinematics import joint_positions
    elbow = joint_positions(scenario.scene.arm.link_lengths, start)[1]
    box = PolygonObstacle(tuple(map(tuple, elbow + np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05],
                                                             [-0.05, 0.05]]))))
    walled = replace(scenario, scene=Scene(scenario.scene.arm, (box,)))
    _, result = _plan(walled)
    assert result.status is Status.INFEASIBLE and result.certificate.reason is Reason.START_IN_COLLISION


@pytest.mark.parametrize("budget", [0.002, 0.02, 0.2])
@pytest.mark.parametrize("name", SHARED)
def test_a_short_budget_never_answers_the_other_way(name, budget):
    """However the budget falls between the two models, the answer is the label or unknown."""
    scenario = load_scenario(MAPS / f"{name}.yaml")
    label = _label(name)
    _, result = _plan(scenario, budget=budget)
    assert result.status.value in (label, "unknown"), result.message
    if label == "unknown":
        assert result.status is Status.UNKNOWN
