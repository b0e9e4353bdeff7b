import math

import numpy as np

from fibration_ros.stages.base_stage import (build_base_stage, build_occupancy, component_samples, link1_arc,
                                      toroidal_components)
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Arm, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker
from fibration_ros.stages.workspace import Lattice

SCENARIOS = "../shared/scenarios"


def test_components_merge_across_both_seams():
    free = np.zeros((12, 12), dtype=bool)
    free[:2, 3] = free[-2:, 3] = True        # crosses the q1 seam
    free[6, :2] = free[6, -3:] = True        # crosses the q2 seam
    free[9, 9] = True                        # isolated
    labels = toroidal_components(free)
    assert labels[0, 3] == labels[11, 3] != 0
    assert labels[6, 0] == labels[6, 11] != 0
    assert len({labels[0, 3], labels[6, 0], labels[9, 9]}) == 3
    assert (labels[~free] == 0).all()


def test_diagonal_contact_does_not_connect():
    free = np.zeros((6, 6), dtype=bool)
    free[1, 1] = free[2, 2] = True
    labels = toroidal_components(free)
    assert labels[1, 1] != labels[2, 2]


def test_blocked_cells_collide_everywhere_inside():
    """Conservative cells: every sampled configuration of a blocked cell collides (exactly)."""
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    arm = Arm(scenario.scene.arm.link_lengths[:2], (), 0.05)
    scene = Scene(arm, scenario.scene.obstacles + (circle_obstacle([0.0, -0.9], 0.2),))
    occupancy = build_occupancy(scene, 128)
    blocked = np.argwhere(~occupancy.free)
    assert len(blocked) > 200
    rng = np.random.default_rng(3)
    h = occupancy.half_width
    centers = occupancy.centers()
    samples = centers[blocked] + rng.uniform(-h, h, (len(blocked), 2))
    corners = centers[blocked] + h * rng.choice([-1.0, 1.0], (len(blocked), 2))
    checker = ArmChecker(scene)
    for q in (samples, corners):
        assert (checker.link_clearances(q).min(axis=1) <= 0).all()


def test_a_free_configuration_never_falls_in_a_blocked_cell():
    scenario = load_scenario(f"{SCENARIOS}/caged_base_5r.yaml")
    scene = Scene(Arm(scenario.scene.arm.link_lengths[:2]), scenario.scene.obstacles)
    occupancy = build_occupancy(scene, 256)
    q = np.random.default_rng(5).uniform(-math.pi, math.pi, (5000, 2))
    free = ArmChecker(scene).link_clearances(q).min(axis=1) > 0
    cells = np.array([occupancy.cell_of(*c) for c in q[free]])
    assert occupancy.free[cells[:, 0], cells[:, 1]].all()


def test_caged_base_component_is_a_sector_and_r2_carries_det_j_labels():
    scenario = load_scenario(f"{SCENARIOS}/caged_base_5r.yaml")
    occupancy = build_occupancy(scenario.scene, 256)
    lattice = Lattice(0.04, 4.0)
    base = build_base_stage(scenario.scene, occupancy, occupancy.cell_of(*scenario.query.start[:2]), lattice)
    q1 = occupancy.centers()[np.unique(base.cells[:, 0])]
    assert 0.1 < q1.min() and q1.max() < 1.1           # link 1 is pinned between the posts
    assert set(np.unique(base.r2.branch)) == {-1, 0, 1}
    # the start's own elbow position is in R_1R and its link-2 tip in R_2R
    start = np.array(scenario.query.start)
    elbow = np.array([math.cos(start[0]), math.sin(start[0])])
    tip = elbow + np.array([math.cos(start[0] + start[1]), math.sin(start[0] + start[1])])
    assert base.r1.distance_to(elbow) == 0.0 and base.r2.distance_to(tip) == 0.0


def test_open_scene_component_wraps_around_the_q1_seam():
    scene = Scene(Arm((1.0, 1.0)), (polygon_obstacle([[1.1, 0.3], [1.5, 0.3], [1.5, 0.7], [1.1, 0.7]]),))
    occupancy = build_occupancy(scene, 128)
    assert (~occupancy.free).sum() > 50
    assert occupancy.components[0, 10] == occupancy.components[127, 10] != 0
    assert len(np.unique(occupancy.components)) == 2   # one free component plus 'blocked'


def test_link_1_alone_turns_through_an_arc_that_holds_the_base_component():
    """Links 2.. only remove configurations: the start's base component lies over link 1's arc."""
    scenario = load_scenario(f"{SCENARIOS}/caged_base_5r.yaml")
    occupancy = build_occupancy(scenario.scene, 256)
    start = scenario.query.start
    arc = link1_arc(scenario.scene, 256, start[0])
    samples = component_samples(scenario.scene, occupancy, occupancy.cell_of(*start[:2]))
    centres = occupancy.centers(0)
    assert set(centres[samples.q1_cells]) <= set(arc)
    assert 0.1 < arc.min() and arc.max() < 1.1 and len(arc) < 64   # pinned between the posts
    # without the posts link 1 turns all the way round, across the q1 = +-pi seam
    assert len(link1_arc(Scene(scenario.scene.arm, ()), 256, start[0])) == 256
    one_post = Scene(scenario.scene.arm, scenario.scene.obstacles[:1])
    wrapped = link1_arc(one_post, 256, start[0])
    assert 128 < len(wrapped) < 256 and wrapped.min() < -3.1 and wrapped.max() > 3.1


def test_the_component_disks_are_the_base_stage_marks():
    """R_1R and R_2R are the lattice cells the component's disks meet (before the clip)."""
    scenario = load_scenario(f"{SCENARIOS}/paper_5r.yaml")
    occupancy = build_occupancy(scenario.scene, 128)
    cell = occupancy.cell_of(*scenario.query.start[:2])
    lattice = Lattice(0.04, 4.0)
    samples = component_samples(scenario.scene, occupancy, cell)
    base = build_base_stage(scenario.scene, occupancy, cell, lattice)
    r1 = lattice.mark(samples.elbows, samples.elbow_uncertainty)
    r2 = lattice.mark(samples.tips, samples.tip_uncertainty)
    assert not (base.r1.mask & ~r1).any() and not (base.r2.mask & ~r2).any()
    assert base.r2.cell_count > 0.8 * r2.sum()   # the clip drops only cells inside obstacles
