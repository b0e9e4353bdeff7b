"""Soak: about a minute of everything at once on one node with auto_replan, then it must still
answer correctly, with no error logged and flat resident memory.

Joint states stream with the arm creeping, obstacles arrive in bursts (valid ones beside the
arm, invalid ones among them), the goal switches between two reachable targets, ~/plan is
called in a loop and ~/clear_obstacles now and then.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
from ros_harness.node_process import installed_config, planning_process_pid, rss_kib
from ros_harness.planner_io import PlannerIO, square, trajectory_positions
from oracles.independent_checker import check_trajectory
from std_srvs.srv import Trigger

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query

JOINTS = ["joint1", "joint2", "joint3"]
SOAK_S = float(os.environ.get("FIBRATION_SOAK_S", "60"))
GOALS = [(-1.6, -1.0), (-1.2, -1.4)]
# out of the 3R arm's reach (2.6 m): they change the obstacle set, never the answer
HARMLESS = [square(3.0 + 0.3 * i, -3.0, 0.1) for i in range(5)]
BAD = [(0.0, 0.0), (float("nan"), 1.0), (1.0, 1.0)]


@pytest.fixture(scope="module")
def paper(scenarios):
    return load_scenario(scenarios / "paper_3r.yaml")


def test_a_minute_of_mixed_traffic(start_node, ros_install, probe, paper):
    node = start_node(installed_config(ros_install, "paper_3r.yaml"), auto_replan=True)
    io = PlannerIO(probe, JOINTS)
    io.set_start(paper.query.start)
    assert io.plan().success
    worker = planning_process_pid(node.process.pid)
    before = {"node": rss_kib(node.process.pid), "planning process": rss_kib(worker)}

    answers = {"feasible": 0, "infeasible": 0, "unknown": 0}
    began, rounds = time.monotonic(), 0
    while time.monotonic() - began < SOAK_S:
        rounds += 1
        # the arm creeps around the start (auto_replan follows it once it leaves the plan)
        wobble = 0.08 * math.sin(rounds / 3)
        io.start = [paper.query.start[0] + wobble, *paper.query.start[1:]]
        for i in range(40):
            io.obstacle(i % len(HARMLESS), HARMLESS[(i + rounds) % len(HARMLESS)])
            if i % 10 == 0:
                io.obstacle(99, BAD)
        if rounds % 4 == 0:
            io.set_goal(*GOALS[(rounds // 4) % 2])
        if rounds % 7 == 0:
            assert io.probe.call(Trigger, io.name("clear_obstacles")).success
        response = io.plan()
        answers[response.message.split(":")[0]] += 1
        time.sleep(0.1)
    after = {"node": rss_kib(node.process.pid), "planning process": rss_kib(worker)}
    print(f"\nsoak: {rounds} rounds in {time.monotonic() - began:.0f} s, answers {answers}; "
          "resident memory (KiB) before / after: " + ", ".join(
              f"{name} {before[name]} / {after[name]}" for name in before))

    # settled again: the node answers the paper's query correctly
    io.start = list(paper.query.start)
    io.set_goal(*paper.query.goal)
    io.inputs(lambda v: v["start"] == str(list(paper.query.start))
              and v["goal"] == str(list(paper.query.goal)))
    assert io.probe.call(Trigger, io.name("clear_obstacles")).success
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    positions = trajectory_positions(io.trajectories.wait_for(after=mark))
    np.testing.assert_allclose(positions[0], paper.query.start, atol=1e-12)
    report = check_trajectory(paper.scene, Query(paper.query.start, paper.query.goal),
                              positions)
    assert report.ok, report.detail

    assert answers["feasible"] > 0 and answers["infeasible"] == 0, answers
    log = node.output()
    assert "Traceback" not in log and "[ERROR]" not in log, log[-3000:]
    assert planning_process_pid(node.process.pid) == worker, "the planning process was replaced"
    for name in before:
        assert after[name] - before[name] < 30 * 1024, f"{name} grew: {before} -> {after}"
