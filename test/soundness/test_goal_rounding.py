"""A feasible answer's final tip lies within the goal's tolerance for the exact forward
kinematics of its float angles, not only for the float ones.

The reproducers (test/adversarial/float_goal/) are starts whose float tip sits on the goal disk's
float boundary while the true tip lies 1e-16..2e-13 m outside; in three the disk lies wholly
beyond the arm's reach, so no answer but infeasible or unknown is right. Generated cases put
the goal at the start's own float tip with tolerances from 1e-300 to 1e-12 m.
"""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from repo_paths import SCENARIOS, TEST  # noqa: E402

HERE = TEST

from adversarial import attack_budgets  # noqa: E402

from fibration_ros.core.kinematics import tip_position  # noqa: E402
from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402

REPRODUCERS = sorted((HERE / "adversarial" / "float_goal").glob("*.yaml"))


@pytest.mark.parametrize("path", REPRODUCERS, ids=[p.stem for p in REPRODUCERS])
def test_no_feasible_answer_whose_true_tip_misses_the_goal(path):
    scenario = load_scenario(path)
    result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=1.0)
    assert attack_budgets.referee(scenario, result) is None
    if attack_budgets.goal_disk_beyond_reach(scenario):
        assert result.status.value != "feasible"


@pytest.mark.parametrize("tolerance", [1e-300, 1e-20, 1e-16, 1e-12])
def test_a_goal_at_the_starts_own_float_tip(tolerance):
    scenario = load_scenario(SCENARIOS / "paper_3r.yaml")
    tip = tip_position(scenario.scene.arm.link_lengths, np.asarray(scenario.query.start))
    query = Query(scenario.query.start, tuple(float(v) for v in tip), tolerance)
    result = FibrationPlanner(scenario.scene).plan(query, time_budget=0.5)
    assert attack_budgets.referee(dataclasses.replace(scenario, query=query), result) is None


CRASHES = sorted((HERE / "adversarial" / "goal_kinds").glob("crash_*.yaml"))


@pytest.mark.parametrize("path", CRASHES, ids=[p.stem for p in CRASHES])
def test_a_tolerance_too_large_for_the_geometry_is_refused_with_the_reason(path):
    """Tolerances of 1e300 m or rad once overflowed the joint goal's tip relaxation or made GEOS
    raise inside the goal-region certificate; they are bad input, refused when read."""
    from fibration_ros.core.scene import MAX_TOLERANCE, SceneError

    with pytest.raises(SceneError, match=re.escape(f"at most {MAX_TOLERANCE:g}")):
        load_scenario(path)
    for key in ("goal_tolerance", "goal_orientation_tolerance", "goal_joint_tolerance"):
        with pytest.raises(SceneError, match=key):
            Query((0.0, 0.0), (1.0, 0.0), **{key: 1e200})
