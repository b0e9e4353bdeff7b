"""Joint limits in the proofs: the base grid covers the limit box, never wraps across a limited
joint, and the stage sets built on it prove what only the limits make unreachable (and nothing
that the limits allow)."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from fibration_ros.stages import certificates
from fibration_ros.stages.base_stage import build_base_stage, build_occupancy, toroidal_components
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Arm, Scene, SceneError, circle_obstacle
from fibration_ros.stages.chain import StageCache
from fibration_ros.core.verify import ArmChecker
from fibration_ros.stages.workspace import Lattice
from repo_paths import TARGETS



def test_components_wrap_only_across_continuous_joints():
    free = np.zeros((12, 12), dtype=bool)
    free[:2, 3] = free[-2:, 3] = True        # touches the q1 seam
    free[6, :2] = free[6, -3:] = True        # touches the q2 seam
    both = toroidal_components(free, (True, True))
    q1_limited = toroidal_components(free, (False, True))
    q2_limited = toroidal_components(free, (True, False))
    assert both[0, 3] == both[11, 3] and both[6, 0] == both[6, 11]
    assert q1_limited[0, 3] != q1_limited[11, 3] and q1_limited[6, 0] == q1_limited[6, 11]
    assert q2_limited[0, 3] == q2_limited[11, 3] and q2_limited[6, 0] != q2_limited[6, 11]


def test_the_grid_covers_the_limit_box_only():
    arm = Arm((1.0, 0.8), joint_limits=((-0.5, 0.5), (0.3, 2.5)))
    occupancy = build_occupancy(Scene(arm), 256)
    step = 2 * math.pi / 256
    for axis, (lower, upper) in enumerate(arm.joint_limits):
        centers = occupancy.centers(axis)
        assert len(centers) == math.ceil((upper - lower) / step)
        # the closed cells cover [lower, upper] and overhang it by less than a cell in all
        assert centers[0] - step / 2 <= lower and centers[-1] + step / 2 >= upper
        assert (centers[-1] - centers[0] + step) - (upper - lower) < step
        assert lower < centers.min() and centers.max() < upper
    assert occupancy.cell_of(0.5, 2.5) == (occupancy.shape[0] - 1, occupancy.shape[1] - 1)
    assert occupancy.cell_of(-0.5, 0.3) == (0, 0)
    for q in [(0.6, 1.0), (0.0, 2.6), (-0.5 - 1e-6, 1.0)]:
        with pytest.raises(SceneError, match="outside its limits"):
            occupancy.cell_of(*q)
    assert not occupancy.wraps[0] and not occupancy.wraps[1]


def test_a_limit_of_a_full_turn_or_more_is_treated_as_continuous():
    occupancy = build_occupancy(Scene(Arm((1.0, 0.8), joint_limits=((-4.0, 4.0), None))), 64)
    assert occupancy.shape == (64, 64) and occupancy.wraps == (True, True)


@pytest.mark.parametrize("limits", [((-0.5, 0.5), (0.3, 2.5)), ((1.0, 3.9), (-3.0, -0.2)), ((-2.0, 2.0), None),
                                    (None, (0.5, 2.0))])
def test_limited_cells_are_conservative(limits):
    """Every sample of a blocked cell collides, and every free configuration inside the limits
    falls in a free cell of the start's kind (exact checks)."""
    obstacles = (circle_obstacle([0.9, 0.9], 0.35), circle_obstacle([-0.2, -1.2], 0.3),
                 circle_obstacle([1.6, -0.3], 0.25))
    scene = Scene(Arm((1.0, 0.8), (), 0.03, limits), obstacles)
    occupancy = build_occupancy(scene, 128)
    blocked = np.argwhere(~occupancy.free)
    assert len(blocked) > 50
    rng = np.random.default_rng(7)
    h = occupancy.half_width
    centers = np.stack([occupancy.centers(0)[blocked[:, 0]], occupancy.centers(1)[blocked[:, 1]]], axis=1)
    checker = ArmChecker(scene)
    for q in (centers + rng.uniform(-h, h, centers.shape), centers + h * rng.choice([-1.0, 1.0], centers.shape)):
        assert (checker.link_clearances(q).min(axis=1) <= 0).all()
    limited = scene.arm.limited[:2]
    lower = np.where(limited, scene.arm.lower[:2], -math.pi)
    upper = np.where(limited, scene.arm.upper[:2], math.pi)
    q = rng.uniform(lower, upper, (4000, 2))
    free = checker.link_clearances(q).min(axis=1) > 0
    cells = np.array([occupancy.cell_of(*c) for c in q[free]])
    assert occupancy.free[cells[:, 0], cells[:, 1]].all()


def test_r1_is_the_arc_the_limits_allow_and_r2_keeps_the_det_j_sign():
    lattice = Lattice(0.02, 2.2)
    for q2_limits, branch in [((0.2, 2.9), 1), ((3.4, 6.0), -1)]:
        arm = Arm((1.0, 0.8), joint_limits=((-0.5, 0.5), q2_limits))
        occupancy = build_occupancy(Scene(arm), 256)
        base = build_base_stage(Scene(arm), occupancy, occupancy.cell_of(0.0, sum(q2_limits) / 2), lattice)
        for angle in np.linspace(-0.5, 0.5, 11):
            assert base.r1.distance_to([math.cos(angle), math.sin(angle)]) == 0.0
        for angle in (0.6, 1.0, math.pi, -1.0):
            assert base.r1.distance_to([math.cos(angle), math.sin(angle)]) > 0.05
        # q2 in (0, pi) is elbow-up only, in (pi, 2 pi) elbow-down only: the labels follow the
        # limits even where q2 leaves [-pi, pi)
        assert set(np.unique(base.r2.branch)) == {branch}
        # every representative configuration lies inside the limits
        rows, cols = np.nonzero(base.r2.mask)
        q = base.r2.representative_configurations(rows, cols)
        q = q[~np.isnan(q).any(axis=1)]
        assert len(q) > 100 and not any(arm.outside_limits(c) for c in q)


def test_the_sector_target_is_proved_at_stage_1():
    scenario = load_scenario(TARGETS / "limits_sector_3r.yaml")
    assert scenario.expect == "infeasible"
    result = FibrationPlanner(scenario.scene).plan(scenario.query)
    assert result.status is Status.INFEASIBLE
    assert result.certificate.stage == 1 and result.certificate.reason is Reason.GOAL_OUT_OF_STAGE_REACH
    # the elbow's arc under the limits stays >= 2.27 m from the goal; links 2-3 reach 1.5 m
    assert result.certificate.evidence["goal_distance_to_stage_set"] > 2.2
    # without the limit the same scene is no proof (the arm simply turns round)
    free_arm = Arm(scenario.scene.arm.link_lengths)
    unlimited = FibrationPlanner(Scene(free_arm, scenario.scene.obstacles)).plan(scenario.query)
    assert unlimited.status is Status.FEASIBLE


def test_the_sector_target_through_the_cli():
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", str(TARGETS / "limits_sector_3r.yaml"),
                           "--json"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == "infeasible"
    assert answer["certificate"]["stage"] == 1 and answer["certificate"]["reason"] == "goal_out_of_stage_reach"


def test_a_goal_reachable_only_the_long_way_round_is_not_proved_infeasible():
    """limits_long_way_3r: joint 1 may not cross +-pi, so the arm must turn 4.8 rad; the limit box
    must still hold that path, so no stage may prove the goal out of reach."""
    scenario = load_scenario(TARGETS / "limits_long_way_3r.yaml")
    scene, query = scenario.scene, scenario.query
    work = {"time_s": {}, "stage_link_checks": 0}
    resolution = Resolution()
    chain = StageCache(scene).chain(resolution, query.start, work)
    for m in range(1, scene.arm.n + 1):
        stage = chain.get(m, work)
        assert certificates.check_stage(scene, query, stage, {}) is None
    assert chain.get(scene.arm.n, work).distance_to(query.goal) == 0.0
    assert FibrationPlanner(scene).plan(query).status is not Status.INFEASIBLE
