"""The stage workspaces over-approximate: every free configuration of the start's base component
has the tip of each link m inside R_mR."""
import numpy as np
import pytest

from fibration_ros.kinematics import joint_positions
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.scene import load_scenario
from fibration_ros.verify import ArmChecker

SCENARIOS = "../shared/scenarios"


@pytest.mark.parametrize("name, resolution", [
    ("paper_5r", Resolution()),
    ("slot_wide_5r", Resolution()),
    ("caged_base_5r", Resolution(base_grid=64, lattice_cell=0.1, fiber_samples=16)),
])
def test_every_free_configuration_of_the_component_lies_in_the_stage_sets(name, resolution):
    scenario = load_scenario(f"{SCENARIOS}/{name}.yaml")
    planner = FibrationPlanner(scenario.scene, resolution)
    stages = planner.stage_workspaces(scenario.query.start)
    occupancy = planner.stages.occupancy[resolution.base_grid]
    component = occupancy.components[occupancy.cell_of(*scenario.query.start[:2])]
    rng = np.random.default_rng(11)
    start = np.array(scenario.query.start)
    q = np.vstack([start + rng.normal(0, 0.8, (20000, 5)), rng.uniform(-np.pi, np.pi, (20000, 5))])
    free = (ArmChecker(scenario.scene).link_clearances(q) > 0).all(axis=1)
    cells = np.array([occupancy.cell_of(a, b) for a, b in q[free, :2]])
    in_component = occupancy.components[cells[:, 0], cells[:, 1]] == component
    samples = q[free][in_component]
    assert len(samples) > 1000
    points = joint_positions(scenario.scene.arm.link_lengths, samples)
    for stage in stages:
        lattice = stage.lattice
        index = lattice.index(points[:, stage.stage])
        assert stage.mask[index[:, 0], index[:, 1]].all(), f"R_{stage.stage}R misses a reachable position"
    # and the sets are not trivially everything
    assert stages[-1].cell_count < stages[-1].mask.size


def test_a_lift_never_loses_samples_that_land_beyond_the_lattice():
    scenario = load_scenario(f"{SCENARIOS}/paper_3r.yaml")
    coarse = Resolution(base_grid=64, lattice_cell=0.3, fiber_samples=16)
    stages = FibrationPlanner(scenario.scene, coarse).stage_workspaces(scenario.query.start)
    tip_far = joint_positions(scenario.scene.arm.link_lengths, np.array([0.0, 0.0, 0.0]))[-1]  # full reach
    assert stages[-1].distance_to(tip_far) == 0.0


def test_representatives_reach_their_cells_from_the_start_component():
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    planner = FibrationPlanner(scenario.scene)
    stages = planner.stage_workspaces(scenario.query.start)
    occupancy = planner.stages.occupancy[Resolution().base_grid]
    component = occupancy.components[occupancy.cell_of(*scenario.query.start[:2])]
    for stage in stages[1:]:
        rows, cols = np.nonzero(stage.mask)
        q = stage.representative_configurations(rows, cols)
        have = ~np.isnan(q).any(axis=1)
        assert have.mean() > 0.2 and q.shape[1] == stage.stage
        tips = joint_positions(scenario.scene.arm.link_lengths[:stage.stage], q[have])[:, -1]
        drift = np.linalg.norm(tips - stage.lattice.centers(rows[have], cols[have]), axis=1)
        # each stage adds at most half a cell diagonal: the sample sits at the pivot cell's centre
        assert drift.max() <= (stage.stage - 1) * stage.cell_size / np.sqrt(2) + 1e-9
        base = np.array([occupancy.cell_of(a, b) for a, b in q[have][:500, :2]])
        assert (occupancy.components[base[:, 0], base[:, 1]] == component).all()
