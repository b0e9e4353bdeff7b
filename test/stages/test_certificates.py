import numpy as np

from fibration_ros.stages import certificates
from fibration_ros.core.result import Reason
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker
from fibration_ros.stages.workspace import Lattice, StageWorkspace

ARM = Arm((1.0, 1.0, 0.6))


def query(goal, tolerance=0.02):
    return Query((0.0, 0.5, 0.5), goal, tolerance)


def test_goal_beyond_total_length_and_inside_inner_reach():
    assert certificates.check_reach(Scene(ARM), query((2.7, 0.0))).reason is Reason.GOAL_BEYOND_REACH
    assert certificates.check_reach(Scene(ARM), query((2.6, 0.0))) is None   # exactly reachable
    long_first = Scene(Arm((2.0, 0.5, 0.3)))
    assert certificates.check_reach(long_first, query((0.5, 0.0))).reason is Reason.GOAL_INSIDE_INNER_REACH
    assert certificates.check_reach(long_first, query((1.3, 0.0))) is None


def test_goal_in_an_obstacle_needs_the_whole_tolerance_disk_inside():
    scene = Scene(ARM, (circle_obstacle([1.5, 0.0], 0.2),))
    assert certificates.check_goal_region(scene, query((1.5, 0.0))).reason is Reason.GOAL_IN_OBSTACLE
    assert certificates.check_goal_region(scene, query((1.5, 0.0), 0.25)) is None
    thick = Scene(Arm((1.0, 1.0, 0.6), (), 0.05), scene.obstacles)
    assert certificates.check_goal_region(thick, query((1.5, 0.2))).reason is Reason.GOAL_IN_OBSTACLE


def test_goal_cut_off_from_the_base():
    ring = polygon_obstacle([[1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [1.0, 0.5]],
                            [[[1.2, -0.3], [1.8, -0.3], [1.8, 0.3], [1.2, 0.3]]])
    certificate = certificates.check_goal_region(Scene(ARM, (ring,)), query((1.5, 0.0)))
    assert certificate.reason is Reason.GOAL_REGION_DISCONNECTED and certificate.stage == 0
    assert certificates.check_goal_region(Scene(ARM, (ring,)), query((0.5, 0.0))) is None


def _start_certificate(arm: Arm, obstacle):
    checker = ArmChecker(Scene(arm, (obstacle,)))
    start = np.zeros(arm.n)   # every link on y = 0, its float positions exact
    return certificates.check_start(checker.link_contacts(start)[0], checker.float_clearances(start)[0])


def _square(bottom: float, x: float = 0.3, size: float = 0.2):
    return polygon_obstacle([[x, bottom], [x + size, bottom], [x + size, bottom + size], [x, bottom + size]])


def test_start_collision():
    thin, thick = Arm((1.0, 0.8)), Arm((1.0, 0.8), (), 0.01)
    assert _start_certificate(thin, _square(-0.1)).reason is Reason.START_IN_COLLISION
    assert _start_certificate(thin, _square(0.1)) is None
    # touching at the float positions proves nothing (rounding may have put them there), but
    # the base is exact: an obstacle's vertex on it is contact
    assert _start_certificate(thin, _square(0.0)) is None
    base_corner = polygon_obstacle([[0.0, 0.0], [-0.2, 0.1], [-0.2, -0.1]])
    assert _start_certificate(thin, base_corner).reason is Reason.START_IN_COLLISION
    # a link crossing a thin sliver: the witness point inside is deep enough
    assert _start_certificate(thin, polygon_obstacle([[0.5, -0.1], [0.5001, -0.1], [0.5001, 0.1], [0.5, 0.1]])).reason \
        is Reason.START_IN_COLLISION
    # a float distance decides contact only beyond its rounding: a thick link exactly its radius
    # from an edge, or a link tangent to a circle, is no proof either way (the planner: unknown)
    assert _start_certificate(thick, _square(0.01)) is None
    assert _start_certificate(thick, _square(0.005)).reason is Reason.START_IN_COLLISION
    assert _start_certificate(thin, circle_obstacle([0.4, 0.1], 0.1)) is None
    assert _start_certificate(thin, circle_obstacle([0.4, 0.1], 0.1 + 1e-9)).reason is Reason.START_IN_COLLISION
    assert _start_certificate(thin, _square(1e-13)) is None


def test_remaining_reach_rule_uses_the_chain_beyond_the_stage():
    lattice = Lattice(0.1, 3.0)
    mask = np.zeros((lattice.size, lattice.size), dtype=bool)
    mask[lattice.index(np.array([[1.0, 0.0]]))[0, 0], lattice.index(np.array([[1.0, 0.0]]))[0, 1]] = True
    stage1 = StageWorkspace(1, lattice, mask, mask)
    # tip is at most 1.6 from the tip of link 1: a goal 1.5 away is not excluded, 1.9 away is
    assert certificates.check_stage(Scene(ARM), query((-0.5, 0.0)), stage1, {}) is None
    proof = certificates.check_stage(Scene(ARM), query((-1.0, 0.0)), stage1, {})
    assert proof.reason is Reason.GOAL_OUT_OF_STAGE_REACH and proof.stage == 1
    assert proof.evidence["remaining_reach"] == 1.6
    assert 1.85 < proof.evidence["goal_distance_to_stage_set"] <= 2.0
    # the paper's literal rule (goal not in R_1R) would wrongly reject this reachable goal
    assert certificates.check_stage(Scene(ARM), query((1.0, 1.0)), stage1, {}) is None
