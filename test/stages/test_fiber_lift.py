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


@pytest.mark.parametrize("path, coarse, depth, shrinks", [
    (f"{TARGETS}/caged_link3_3r.yaml", Resolution(base_grid=128, lattice_cell=0.08, fiber_samples=32), 2, True),
    (f"{SCENARIOS}/caged_base_5r.yaml", Resolution(base_grid=64, lattice_cell=0.1, fiber_samples=16), 2, True),
    (f"{SCENARIOS}/paper_5r.yaml", Resolution(base_grid=128, lattice_cell=0.08, fiber_samples=32), 1, False),
])
def test_a_refinement_where_uncertain_keeps_every_reachable_pair_and_closes_the_gap(path, coarse, depth, shrinks):
    """A refinement pass (stages/refinement: the base grid twice as fine, each lift's uncertain
    pairs of the start's component split down to ``depth``): every configuration the start
    reaches still has its tips in the refined sets' fine covers and its (pivot cell, bin) pairs
    in their components; the refined sets are no larger (among obstacles that cage the arm,
    smaller) and no nearer the goal."""
    from fibration_ros.stages.refinement import RefinedChain
    scenario = load_scenario(path)
    planner = FibrationPlanner(scenario.scene, coarse)
    start = np.asarray(scenario.query.start, dtype=float)
    work = {"time_s": {}, "stage_link_checks": 0}
    n = scenario.scene.arm.n
    coarse_chain = planner.stages.chain(coarse, start, work)
    coarse_stages = [coarse_chain.get(m, work) for m in range(1, n + 1)]
    occupancy = planner.stages.base_occupancy(2 * coarse.base_grid, work)
    refined = RefinedChain(scenario.scene, coarse_chain, occupancy, depth, planner.stages.blocked)
    fine_stages = [refined.get(m) for m in range(1, n + 1)]
    samples = reachable_configurations(scenario, 200, 200)
    points = joint_positions(scenario.scene.arm.link_lengths, samples)
    orientations = np.cumsum(samples, axis=1)
    for fine_stage in fine_stages:
        m = fine_stage.stage
        assert fine_stage.certifiable and fine_stage.cover.level == depth
        index = fine_stage.cover.fine.index(points[:, m])
        assert fine_stage.cover.mask[index[:, 0], index[:, 1]].all(), f"refined R_{m}R misses a reachable position"
        index = fine_stage.lattice.index(points[:, m])
        assert fine_stage.mask[index[:, 0], index[:, 1]].all()
        if m > 2:
            component = fine_stage.fiber_component
            pivot = fine_stage.lattice.index(points[:, m - 1])
            bins = ((orientations[:, m - 1] + math.pi) % (2 * math.pi)) // (2 * math.pi / component.shape[2])
            assert component[pivot[:, 0], pivot[:, 1], bins.astype(int)].all()
            assert fine_stage.evidence["refined_depth"] >= 1
    fine_area = [f.cover.mask.sum() * f.cover.fine.cell ** 2 for f in fine_stages]
    coarse_area = [c.cell_count * c.cell_size ** 2 for c in coarse_stages]
    assert all(f <= c for f, c in zip(fine_area, coarse_area)), (fine_area, coarse_area)
    assert not shrinks or fine_area[-1] < 0.9 * coarse_area[-1], (fine_area, coarse_area)
    goal = scenario.query.goal
    assert fine_stages[-1].distance_to(goal) >= coarse_stages[-1].distance_to(goal)


def test_components_through_the_pivots_are_the_volumes():
    """``pair_components`` (full columns as 2-D components, the partly kept pivots' pairs as
    nodes) partitions the kept pairs exactly as labelling the whole volume does."""
    from fibration_ros.stages.pair_components import pair_components
    rng = np.random.default_rng(11)
    compared = 0
    for trial in range(60):
        side, samples = int(rng.integers(3, 12)), int(rng.choice([2, 3, 8, 16]))
        cells = np.argwhere(rng.random((side, side)) < rng.uniform(0.4, 1.0))
        rows, cols = cells[:, 0] + 5, cells[:, 1] + 7
        kept = np.ones((len(rows), samples), dtype=bool)
        partly = rng.random(len(rows)) < rng.uniform(0.0, 0.25)
        kept[partly] = rng.random((int(partly.sum()), samples)) < 0.6
        kept[rng.random(len(rows)) < 0.05] = False
        found = pair_components(rows, cols, kept)
        if found is None or not len(rows):
            continue
        labels = np.full(kept.shape, -1)
        for component in range(-1, 400):
            labels[found.mask(component)] = component
        count = found.count
        volume = np.zeros((rows.max() + 1, cols.max() + 1, samples), dtype=bool)
        volume[rows, cols] = kept
        box_labels, root, box_count = fiber_components(volume)
        reference = root[box_labels[rows, cols]]
        assert count == box_count
        assert ((labels >= 0) == kept).all()
        # the same partition: a one-to-one map between the two labellings
        pairs = {(int(a), int(b)) for a, b in zip(labels[kept], reference[kept])}
        assert len({a for a, _ in pairs}) == len({b for _, b in pairs}) == len(pairs)
        compared += 1
    assert compared > 40
