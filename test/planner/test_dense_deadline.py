"""A dense plan and its deadline, told by its outcome and stats (no timing asserted: the wall
times are benchmarks/dense_inputs.py's): a plan the wall cuts says so, and plans the wall does
not cut give the same trajectory, as the docs state."""
from __future__ import annotations

import time

import numpy as np
import pytest

from benchmarks.dense_inputs import dense_scene
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import parse_scenario
from fibration_ros.planner import FibrationPlanner, forget_shared_caches
from fibration_ros.planner.deadline import Budget


def test_a_dense_plan_cut_by_its_deadline_says_so():
    """A plan whose wall budget ends while its stages are built: unknown (timeout), the level's
    outcome says time ran out, and the stats say the wall clock cut it (no timing asserted)."""
    scenario = parse_scenario(dense_scene("blobs_5x5000", 2))
    forget_shared_caches()
    # scheduled for 2 s, its wall deadline 0.05 s away (as a caller that waited passes it)
    result = FibrationPlanner(scenario.scene, Resolution(base_grid=1024)).plan(
        scenario.query, time_budget=Budget(2.0, time.monotonic() + 0.05))
    assert result.status is Status.UNKNOWN and result.stats["cut_by_wall"], result.message
    assert "time ran out" in result.message


def test_runs_the_wall_does_not_cut_give_the_same_trajectory():
    """The determinism the docs state: among dense outlines, two plans of the same inputs and
    seed that the wall clock did not cut give the same answer and trajectory."""
    scenario = parse_scenario(dense_scene("blobs_5x5000", 0))
    runs = []
    for _ in range(2):
        forget_shared_caches()
        runs.append(FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=2.0, seed=3))
    if any(run.stats["cut_by_wall"] for run in runs):
        pytest.skip("the machine was too loaded for a 2 s budget: a cut run may differ, as documented")
    assert runs[0].status is runs[1].status is Status.FEASIBLE
    np.testing.assert_array_equal(runs[0].trajectory.positions, runs[1].trajectory.positions)
