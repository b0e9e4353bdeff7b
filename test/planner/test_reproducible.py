"""The same scene, query and seed give the same trajectory: from a fresh planner or a warm one,
in another process (the CLI), and with the machine busy (the plan's steps are scheduled on its
work clock, core/work_clock, not on the wall)."""
from __future__ import annotations

import json
import multiprocessing
import subprocess
import sys

import numpy as np
import pytest

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.planner import FibrationPlanner
from repo_paths import REPO

ROOT = REPO
SHARED = ROOT / ".." / "shared"
# answered by the first motion, by the search before any stage, after the stages, a pose goal
# and a joint goal
SCENES = [ROOT / "test/benchmarks/scenes_search/easy_020r.yaml", SHARED / "scenarios/paper_5r.yaml",
          ROOT / "test/benchmarks/scenes/ompl_corridor_10.yaml", SHARED / "scenarios/slot_wide_5r.yaml",
          SHARED / "targets/goal_pose_paper_3r.yaml", SHARED / "targets/goal_joints_paper_3r.yaml"]
# far more than any of them takes, so the wall clock never cuts a run short
BUDGET = 30.0


def positions(planner: FibrationPlanner, scenario, seed: int = 0) -> np.ndarray:
    result = planner.plan(scenario.query, time_budget=BUDGET, seed=seed)
    assert result.trajectory is not None, result.message
    return np.asarray(result.trajectory.positions)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_fresh_and_warm_planners_give_the_same_trajectory(path):
    scenario = load_scenario(path)
    first = positions(FibrationPlanner(scenario.scene), scenario)
    again = positions(FibrationPlanner(scenario.scene), scenario)
    warm = FibrationPlanner(scenario.scene)
    warm.stage_workspaces(np.asarray(scenario.query.start, dtype=float))   # every stage cached
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(positions(warm, scenario), first)
    np.testing.assert_array_equal(positions(warm, scenario), first)        # and planned before


def test_another_seed_gives_a_trajectory_of_its_own():
    scenario = load_scenario(ROOT / "test/benchmarks/scenes/ompl_corridor_10.yaml")
    first = positions(FibrationPlanner(scenario.scene), scenario, seed=0)
    other = positions(FibrationPlanner(scenario.scene), scenario, seed=1)
    assert first.shape != other.shape or not np.array_equal(first, other)


def _spin(stop) -> None:
    while not stop.is_set():
        sum(i * i for i in range(10000))


def test_a_busy_machine_gives_the_same_trajectory():
    """Two processes spinning on this 2-core machine halve the planner's speed; the wall-clock
    schedule this replaced gave another path under such load."""
    scenario = load_scenario(ROOT / "test/benchmarks/scenes/ompl_corridor_10.yaml")
    quiet = positions(FibrationPlanner(scenario.scene), scenario)
    stop = multiprocessing.Event()
    spinners = [multiprocessing.Process(target=_spin, args=(stop,)) for _ in range(2)]
    for spinner in spinners:
        spinner.start()
    try:
        busy = positions(FibrationPlanner(scenario.scene), scenario)
    finally:
        stop.set()
        for spinner in spinners:
            spinner.join(10)
    np.testing.assert_array_equal(busy, quiet)


def _cli(*args) -> dict:
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", *map(str, args), "--json"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_cli_gives_the_same_trajectory_in_every_process_and_the_planner_the_cli_gives():
    path = ROOT / "test/benchmarks/scenes/ompl_corridor_10.yaml"
    first = _cli(path, "--seed", "7", "--time-budget", BUDGET)
    second = _cli(path, "--seed", "7", "--time-budget", BUDGET)
    assert first["status"] == "feasible"
    assert second["trajectory"] == first["trajectory"]
    scenario = load_scenario(path)
    in_process = positions(FibrationPlanner(scenario.scene), scenario, seed=7)
    np.testing.assert_array_equal(np.asarray(first["trajectory"]["positions"]), in_process)
