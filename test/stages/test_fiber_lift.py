"""The stage workspaces over-approximate what the start can reach: every configuration reached
from the start by a collision-free motion has the tip of each link m inside R_mR, and its
(pivot cell, orientation bin) pair inside the lift's fiber component; the lifts keep only the
start's component, and the stage cache reuses a lift exactly for starts in that component."""
import math

import numpy as np
import pytest

from fibration_ros.stages.fiber_lift import fiber_components, orientation_bin
from fibration_ros.core.kinematics import joint_positions
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.scenario_file import load_scenario
from oracles.independent_checker import Clearance

SCENARIOS = "../shared/scenarios"
TARGETS = "../shared/targets"


def reachable_configurations(scenario, walkers: int, steps: int, seed: int = 3) -> np.ndarray:
    """Random walks from the start whose every step is a certified free motion: each step moves
    every arm point by at most 0.9 x the current clearance (sum_i |dq_i| x chain length from
    joint i), so the clearance never reaches 0 along it. Returns every configuration visited."""
    lengths = np.asarray(scenario.scene.arm.link_lengths)
    reach = np.cumsum(lengths[::-1])[::-1]   # chain length from joint i to the tip
    clearance = Clearance(scenario.scene)
    rng = np.random.default_rng(seed)
    q = np.repeat(np.asarray(scenario.query.start, dtype=float)[None], walkers, axis=0)
    visited = [q]
    for _ in range(steps):
        c = clearance.of(q)
        assert (c > 0).all()
        direction = rng.normal(size=q.shape)
        move = np.minimum(0.9 * c, 0.15) / (np.abs(direction) @ reach)
        q = q + direction * move[:, None]
        visited.append(q)
    return np.vstack(visited)


@pytest.mark.parametrize("path, resolution, walkers, steps", [
    (f"{SCENARIOS}/paper_5r.yaml", Resolution(), 100, 150),
    (f"{SCENARIOS}/caged_base_5r.yaml", Resolution(base_grid=64, lattice_cell=0.1, fiber_samples=16), 200, 200),
    (f"{TARGETS}/caged_link3_3r.yaml", Resolution(), 300, 300),
])
def test_every_configuration_the_start_reaches_lies_in_the_stage_sets(path, resolution, walkers, steps):
    scenario = load_scenario(path)
    planner = FibrationPlanner(scenario.scene, resolution)
    stages = planner.stage_workspaces(scenario.query.start)
    samples = reachable_configurations(scenario, walkers, steps)
    points = joint_positions(scenario.scene.arm.link_lengths, samples)
    orientations = np.cumsum(samples, axis=1)
    for stage in stages:
        index = stage.lattice.index(points[:, stage.stage])
        assert stage.mask[index[:, 0], index[:, 1]].all(), f"R_{stage.stage}R misses a reachable position"
        assert stage.certifiable
        if stage.stage > 2:
            component = stage.fiber_component
            pivot = stage.lattice.index(points[:, stage.stage - 1])
            bins = ((orientations[:, stage.stage - 1] + math.pi) % (2 * math.pi)) // (2 * math.pi / component.shape[2])
            assert component[pivot[:, 0], pivot[:, 1], bins.astype(int)].all(), \
                f"the fiber component of R_{stage.stage}R misses a reachable pair"
    # and the sets are not trivially everything
    assert stages[-1].cell_count < stages[-1].mask.size


def test_a_caged_link_keeps_only_the_orientations_it_can_turn_to():
    """caged_link3_3r: link 3 cannot turn past the posts beside its pivot. Pointing it at the goal
    (links 1-2 as at the start) is a free configuration of the start's base component, so the
    unconnected lift kept it; the connected lift does not, and the certificate says so."""
    scenario = load_scenario(f"{TARGETS}/caged_link3_3r.yaml")
    lengths, start = scenario.scene.arm.link_lengths, np.array(scenario.query.start)
    elbow = joint_positions(lengths, start)[2]
    toward_goal = math.atan2(scenario.query.goal[1] - elbow[1], scenario.query.goal[0] - elbow[0])
    turned = start.copy()
    turned[2] = toward_goal - start[0] - start[1]
    assert Clearance(scenario.scene).of(turned[None])[0] > 0
    planner = FibrationPlanner(scenario.scene)
    stages = planner.stage_workspaces(start)
    lift3 = stages[2]
    cell = tuple(lift3.lattice.index(elbow))
    assert lift3.fiber_component_holds(cell, orientation_bin(float(np.sum(start)), lift3.fiber_samples))
    assert not lift3.fiber_component_holds(cell, orientation_bin(toward_goal, lift3.fiber_samples))
    assert lift3.evidence["components"] >= 2
    assert lift3.evidence["component_pairs"] < lift3.evidence["free_pairs"]
    result = planner.plan(scenario.query, time_budget=10.0)
    assert result.status.value == "infeasible" and result.certificate.stage == 3
    evidence = result.certificate.evidence
    assert evidence["stage_components"] == lift3.evidence["components"]
    assert evidence["goal_distance_to_stage_set"] > scenario.query.goal_tolerance
    assert evidence["stage_component_cells"] > 0 and evidence["lattice_cell"] == Resolution().lattice_cell


def test_the_stage_cache_reuses_a_lift_only_for_starts_in_its_component():
    scenario = load_scenario(f"{TARGETS}/caged_link3_3r.yaml")
    lengths, start = scenario.scene.arm.link_lengths, np.array(scenario.query.start)
    planner = FibrationPlanner(scenario.scene)
    resolution = planner.resolution

    def lifted(q):
        work = {"time_s": {}, "stage_link_checks": 0}
        chain = planner.stages.chain(resolution, q, work)
        return chain.get(3, work), "lift_3" in work["time_s"]

    first, built = lifted(start)
    assert built
    nearby, built = lifted(start + np.array([0.0, 0.0, 0.01]))   # same components
    assert nearby is first and not built
    elbow = joint_positions(lengths, start)[2]
    toward_goal = math.atan2(scenario.query.goal[1] - elbow[1], scenario.query.goal[0] - elbow[0])
    turned = start.copy()
    turned[2] = toward_goal - start[0] - start[1]                 # link 3 beyond the posts
    other, built = lifted(turned)
    assert built and other is not first
    assert other.distance_to(scenario.query.goal) == 0.0 < first.distance_to(scenario.query.goal)
    again, built = lifted(start)
    assert again is first and not built


def test_fiber_components_merge_across_the_fiber_seam():
    kept = np.zeros((3, 4, 8), dtype=bool)
    kept[1, 1, :3] = kept[1, 1, 5:] = True     # one tube, cut by the seam between bins 7 and 0
    kept[0, 3, 2:5] = True                     # and a separate one (no face contact)
    labels, root, count = fiber_components(kept)
    component = root[labels]
    assert count == 2
    assert component[1, 1, 0] == component[1, 1, 7] != component[0, 3, 3]
    assert (component[~kept] == 0).all()
    kept[1, 1, :] = False                      # no pair meets the seam: nothing to merge
    assert fiber_components(kept)[2] == 1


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


def test_a_lift_that_loses_the_start_pair_claims_nothing():
    """The start's own pair is free, so only rounding can drop it; then the stage (and every stage
    lifted from it) still guides the search but certifies nothing."""
    from fibration_ros.stages import certificates
    from fibration_ros.stages.fiber_lift import lift
    scenario = load_scenario(f"{TARGETS}/caged_link3_3r.yaml")
    planner = FibrationPlanner(scenario.scene)
    stages = planner.stage_workspaces(scenario.query.start)
    resolution = {"lattice_cell": planner.resolution.lattice_cell}
    assert certificates.check_stage(scenario.scene, scenario.query, stages[2], resolution) is not None
    lost, _ = lift(scenario.scene, stages[1], planner.resolution.fiber_samples, ((0, 0), 0))  # a corner cell
    assert not lost.certifiable and lost.fiber_component is None and not lost.evidence["start_pair_kept"]
    assert lost.cell_count >= stages[2].cell_count   # it projects every kept pair instead
    assert certificates.check_stage(scenario.scene, scenario.query, lost, resolution) is None


@pytest.mark.parametrize("path, coarse", [
    (f"{TARGETS}/caged_link3_3r.yaml", Resolution(base_grid=128, lattice_cell=0.08, fiber_samples=32)),
    (f"{SCENARIOS}/caged_base_5r.yaml", Resolution(base_grid=64, lattice_cell=0.1, fiber_samples=16)),
])
def test_a_refinement_within_the_coarser_chain_keeps_every_reachable_pair_and_only_shrinks(path, coarse):
    """The chain one level finer, restricted to the coarser chain (fiber_lift's refinement
    argument): every configuration the start reaches still has its tips and its (pivot cell,
    bin) pairs in the refined sets, and each refined cell's parent cell is in the coarser set."""
    scenario = load_scenario(path)
    planner = FibrationPlanner(scenario.scene, coarse)
    start = np.asarray(scenario.query.start, dtype=float)
    work = {"time_s": {}, "stage_link_checks": 0}
    n = scenario.scene.arm.n
    coarse_chain = planner.stages.chain(coarse, start, work)
    coarse_stages = [coarse_chain.get(m, work) for m in range(1, n + 1)]
    fine = coarse.refined()
    fine_chain = planner.stages.chain(fine, start, work, within=coarse_chain)
    fine_stages = [fine_chain.get(m, work) for m in range(1, n + 1)]
    assert "lift_3_refined" in work["time_s"] and "base_stage_refined" in work["time_s"]
    samples = reachable_configurations(scenario, 200, 200)
    points = joint_positions(scenario.scene.arm.link_lengths, samples)
    orientations = np.cumsum(samples, axis=1)
    for fine_stage, coarse_stage in zip(fine_stages, coarse_stages):
        m = fine_stage.stage
        index = fine_stage.lattice.index(points[:, m])
        assert fine_stage.mask[index[:, 0], index[:, 1]].all(), f"refined R_{m}R misses a reachable position"
        assert fine_stage.certifiable
        rows, cols = np.nonzero(fine_stage.mask)
        parent_rows, parent_cols = fine_stage.lattice.parent_cells(coarse_stage.lattice, rows, cols)
        assert coarse_stage.mask[parent_rows, parent_cols].all(), f"refined R_{m}R grew beyond the coarser one"
        if m > 2:
            component = fine_stage.fiber_component
            pivot = fine_stage.lattice.index(points[:, m - 1])
            bins = ((orientations[:, m - 1] + math.pi) % (2 * math.pi)) // (2 * math.pi / component.shape[2])
            assert component[pivot[:, 0], pivot[:, 1], bins.astype(int)].all()
    # the refinement closes some of the gap: smaller sets (in area), farther from the goal
    assert all(f.cell_count * f.cell_size ** 2 < 0.95 * c.cell_count * c.cell_size ** 2
               for f, c in zip(fine_stages, coarse_stages))
    assert fine_stages[-1].distance_to(scenario.query.goal) > coarse_stages[-1].distance_to(scenario.query.goal)
    # a second start in the same components reuses the refined lifts
    again = {"time_s": {}, "stage_link_checks": 0}
    reused = planner.stages.chain(fine, start + 1e-4, again, within=planner.stages.chain(coarse, start + 1e-4, again))
    assert reused.get(n, again) is fine_stages[-1] and not again["time_s"]
