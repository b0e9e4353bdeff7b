"""Joint goals on limited joints against the adaptive whole-box oracle, which models the limits
(a limited joint's interval exactly, however wide: its 2 pi copies are other joint states), on
generated 3R arms among circles: limits narrower and wider than a turn, goal boxes inside,
straddling and beyond a limit. The planner never answers against the oracle, its trajectories
pass the independent checker inside the limits, and the shared reproducers are decided."""
import json
import math

import numpy as np
import pytest

from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import Scenario, load_scenario
from fibration_ros.core.scene import Arm, Circle, Query, Scene
from fibration_ros.planner import FibrationPlanner
from oracles import torus_octree
from oracles.independent_checker import Clearance, check_trajectory
from repo_paths import SHARED

ADVERSARIAL = SHARED / "adversarial"


def _limited_joint_goal(seed: int) -> Scenario | None:
    rng = np.random.default_rng(seed)
    lengths = tuple(float(v) for v in rng.uniform(0.6, 1.0, 3))
    limits = []
    for _ in range(3):
        if rng.random() < 0.3:
            limits.append(None)
            continue
        width = float(rng.choice([rng.uniform(0.8, 3.0), rng.uniform(6.4, 7.2)]))
        low = float(rng.uniform(-3.6, 3.6 - width)) if width < 7.1 else -3.6
        limits.append((low, low + width))
    arm = Arm(lengths, joint_limits=tuple(limits))
    circles = tuple(Circle(tuple(map(float, rng.uniform(-2.2, 2.2, 2))), float(rng.uniform(0.1, 0.3)))
                    for _ in range(int(rng.integers(0, 4))))
    circles = tuple(c for c in circles if math.hypot(*c.center) > c.radius + 0.05)
    scene = Scene(arm, circles)
    low = np.where(arm.limited, arm.lower, -math.pi)
    high = np.where(arm.limited, arm.upper, math.pi)
    start = rng.uniform(low, high)
    if circles and Clearance(scene).of(start[None])[0] < 0.02:
        return None
    tolerance = float(rng.choice([0.01, 0.05, 0.1]))
    target = rng.uniform(low, high)
    edge = int(rng.integers(0, 3))
    if arm.limited[edge] and rng.random() < 0.5:   # straddle or miss a limit
        target[edge] = arm.upper[edge] + float(rng.uniform(-0.9, 1.5)) * tolerance
    return Scenario(f"limited_joint_goal_{seed}", scene,
                    Query(tuple(map(float, start)), None, goal_joints=tuple(map(float, target)),
                          goal_joint_tolerance=tolerance))


def test_joint_goals_on_limited_joints_agree_with_the_oracle():
    decided = {"feasible": 0, "infeasible": 0}
    for seed in range(40):
        scenario = _limited_joint_goal(seed)
        if scenario is None:
            continue
        verdict = torus_octree.decide(scenario, max_depth=5, max_nodes=2_000_000)
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=3.0)
        arm = scenario.scene.arm
        if result.status is Status.FEASIBLE:
            positions = result.trajectory.positions
            assert check_trajectory(scenario.scene, scenario.query, positions).ok, scenario.name
            assert ((positions >= arm.lower - 1e-12) & (positions <= arm.upper + 1e-12)).all()
        if verdict.answer is not None:
            assert result.status.value in (verdict.answer, "unknown"), (scenario.name, verdict, result.message)
            decided[verdict.answer] += 1
            # what the oracle decides here, the planner decides too (these are easy arms)
            assert result.status.value == verdict.answer, (scenario.name, verdict, result.message)
    assert decided["feasible"] >= 8 and decided["infeasible"] >= 3, decided


@pytest.mark.parametrize("name", ["unknown_wide_limit_joint_goal", "unknown_limit_straddle_joint_goal"])
def test_the_shared_joint_goal_reproducers_are_feasible_at_once(name):
    """Joint 1 limited to [-3.5, 3.5] with the goal q1 = 3.0 (3.0 - 2 pi also inside the limits,
    another state of the joint); a goal box straddling a limit with the start inside it."""
    scenario = load_scenario(ADVERSARIAL / f"{name}.yaml")
    witness = json.loads((ADVERSARIAL / f"{name}.witness.json").read_text())["positions"]
    assert check_trajectory(scenario.scene, scenario.query, np.asarray(witness)).ok
    assert torus_octree.decide(scenario, max_depth=4).answer == "feasible"
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=1.0)
    assert result.status is Status.FEASIBLE, result.message
    assert check_trajectory(scenario.scene, scenario.query, result.trajectory.positions).ok
