"""The adaptive whole-box oracle (oracles/torus_octree.py) against what it claims: its cells'
certainty (drawn configurations checked with the independent clearance), its witnesses (the
independent checker and the limits), the uniform whole-torus grid where that one decides, and
joint limits (which the uniform grid does not model)."""
import math

import numpy as np
import pytest

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Arm, Circle, Query, Scene
from fibration_ros.core.scenario_file import Scenario
from oracles import torus_octree
from oracles.hard_scenes import caged_last_links
from oracles.independent_checker import Clearance, check_trajectory
from oracles.torus_oracle import decide as uniform_decide
from repo_paths import SCENARIOS, TARGETS


def _leaves(scenario, depth: int, root: int = 8):
    """(centres, half-widths, status) of every leaf of a tree split uniformly to ``depth``."""
    axes = torus_octree._axes(scenario.scene.arm, root)
    geometry, goal = torus_octree._geometry(scenario.scene), torus_octree._goal(scenario)
    low, width, wraps, roots = axes
    cells = np.stack(np.meshgrid(*[np.arange(r << depth) for r in roots], indexing="ij"), axis=-1).reshape(-1, len(roots))
    scale = 1.0 / (1 << depth)
    centres = low + (cells + 0.5) * width * scale
    half = np.broadcast_to(0.5 * width * scale, centres.shape)
    status = np.array([torus_octree._classify(c, h, geometry, goal, wraps) for c, h in zip(centres, half)])
    return centres, half, status


@pytest.mark.parametrize("name", ["caged_link3_3r", "limits_sector_3r", "caged_4r"])
def test_the_octree_cells_are_what_they_claim(name):
    """Configurations drawn in certainly blocked cells collide, in certainly free ones they are
    free (the independent clearance), limited joints' cells included."""
    scenario = (caged_last_links(4, 1)[0] if name == "caged_4r" else load_scenario(f"{TARGETS}/{name}.yaml"))
    centres, half, status = _leaves(scenario, {"caged_4r": 1, "caged_link3_3r": 2}.get(name, 3))
    clearance = Clearance(scenario.scene)
    rng = np.random.default_rng(4)
    checked = 0
    for bit, colliding in ((torus_octree.BLOCKED, True), (torus_octree.FREE, False)):
        chosen = np.flatnonzero(status & bit)
        assert len(chosen), f"no cell is {'blocked' if colliding else 'free'}: the test would prove nothing"
        chosen = chosen[rng.integers(0, len(chosen), 3000)]
        q = centres[chosen] + rng.uniform(-1.0, 1.0, centres[chosen].shape) * half[chosen]
        c = clearance.of(q)
        assert ((c <= 0) if colliding else (c > 0)).all()
        checked += len(q)
    assert checked == 6000


@pytest.mark.parametrize("path, expect", [
    (f"{TARGETS}/caged_link3_3r.yaml", "infeasible"),
    (f"{SCENARIOS}/paper_3r.yaml", "feasible"),
    (f"{SCENARIOS}/out_of_reach_3r.yaml", "infeasible"),
    (f"{TARGETS}/limits_sector_3r.yaml", "infeasible"),
    (f"{TARGETS}/limits_long_way_3r.yaml", "feasible"),
    (f"{TARGETS}/goal_joints_other_component_3r.yaml", "infeasible"),
])
def test_the_octree_decides_the_labelled_scenes_and_its_witnesses_hold(path, expect):
    """The shared scenes with a label, limited ones too, each decided the labelled way; a
    feasible verdict's witness passes the independent checker and stays inside the limits, and
    where the uniform grid (no limits) decides, it agrees."""
    scenario = load_scenario(path)
    verdict = torus_octree.decide(scenario, max_depth=6)
    assert verdict.answer == expect == scenario.expect, verdict
    arm = scenario.scene.arm
    if verdict.answer == "feasible":
        report = check_trajectory(scenario.scene, scenario.query, verdict.path)
        assert report.ok, report.detail
        assert ((verdict.path >= arm.lower - 1e-12) & (verdict.path <= arm.upper + 1e-12)).all()
    if not arm.limited.any() and scenario.query.kind == "point":
        assert uniform_decide(scenario, 120) in (None, verdict.answer)


def test_a_joint_limit_wider_than_a_turn_is_an_interval_not_a_circle():
    """Joint 1 limited to [-3.5, 3.5], no obstacles: the joint goal q1 = 3.0 is reached by
    turning joint 1 up, and q1 = 3.0 - 2 pi (also inside the limits) is another state of the
    joint, not the goal; so the witness ends at 3.0. A goal box wholly beyond the limits is
    infeasible, one straddling a limit feasible (its part inside)."""
    arm = Arm((1.0, 0.8, 0.6), joint_limits=((-3.5, 3.5), None, None))
    scene = Scene(arm, (Circle((0.0, 2.7), 0.1),))
    wide = Scenario("wide", scene, Query((0.3, 0.4, 0.5), None, goal_joints=(3.0, 0.4, 0.5), goal_joint_tolerance=0.001))
    verdict = torus_octree.decide(wide, max_depth=5)
    assert verdict.answer == "feasible"
    assert abs(verdict.path[-1][0] - 3.0) <= 0.001 and check_trajectory(scene, wide.query, verdict.path).ok
    beyond = Scenario("beyond", scene, Query((0.3, 0.4, 0.5), None, goal_joints=(3.6, 0.4, 0.5),
                                             goal_joint_tolerance=0.05))
    assert torus_octree.decide(beyond, max_depth=4).answer == "infeasible"
    straddle = Scenario("straddle", scene, Query((0.3, 0.4, 0.5), None, goal_joints=(3.52, 0.4, 0.5),
                                                 goal_joint_tolerance=0.03))
    assert torus_octree.decide(straddle, max_depth=5).answer == "feasible"


def test_the_octree_decides_generated_4r_and_5r_cages_by_splitting_only_where_a_flood_meets():
    """A 4R and a 5R caged last link: infeasible, decided with a small fraction of the cells a
    uniform grid at the deciding depth would hold."""
    for n in (4, 5):
        scenario = caged_last_links(n, 1, first_seed={4: 19, 5: 63}[n])[0]
        verdict = torus_octree.decide(scenario, max_depth=6, max_nodes=2_000_000)
        assert verdict.answer == "infeasible", (scenario.name, verdict)
        uniform = (8 << verdict.depth) ** n
        assert verdict.nodes < 1e-3 * uniform, (verdict.nodes, uniform)
