"""Load and timing over real DDS: an obstacle burst while a plan is in flight, a problem too
large for planning_timeout, and many ~/plan calls in a row (resident memory printed)."""
from __future__ import annotations

import re
import threading
import time

import numpy as np
import pytest
from ros_harness.node_process import JOINTS_5R, installed_config, planning_process_pid, rss_kib
from ros_harness.planner_io import PlannerIO, diagnostic_values, dynamic_rings, square, trajectory_positions
from oracles.independent_checker import check_trajectory
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.parameter import Parameter

from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Scene, polygon_obstacle

JOINTS_3R = ["joint1", "joint2", "joint3"]
ANSWER_SET = re.compile(r"\[obstacles revision (\d+), stamp (\d+)\.(\d{9})\]$")
# stages this fine take minutes to build: far beyond any planning_timeout used here
FINE = {"base_grid": 2048, "lattice_cell": 0.005, "fiber_samples": 1024}
COARSE = {"base_grid": 256, "lattice_cell": 0.04, "fiber_samples": 64}


@pytest.fixture(scope="module")
def paper3(scenarios):
    return load_scenario(scenarios / "paper_3r.yaml")


def wait_future(future, timeout: float = 90.0):
    deadline = time.monotonic() + timeout
    while not future.done():
        assert time.monotonic() < deadline, f"~/plan did not answer within {timeout} s"
        time.sleep(0.02)
    return future.result()


def burst_obstacle(k: int):
    """Update k of the burst: obstacle 100 moved a little, out of the 5R arm's reach (3.8 m),
    so every version of the obstacle set has the same answer and its own position."""
    return square(5.0 + 0.001 * (k % 1000), 5.0, 0.1)


def test_an_obstacle_burst_during_a_plan(start_node, ros_install, probe, paper5):
    start_node(installed_config(ros_install, "paper_5r.yaml"))
    io = PlannerIO(probe, JOINTS_5R)
    io.set_start(paper5.query.start)
    stop, sent = threading.Event(), []

    def burst():
        # about 400 updates per second until told to stop (a bound, should the test hang)
        k = 0
        while not stop.is_set() and k < 40000:
            k += 1
            io.obstacle(100, burst_obstacle(k), stamp_sec=k)
            sent.append(k)
            time.sleep(0.0025)

    thread = threading.Thread(target=burst, daemon=True)
    thread.start()
    try:
        io.inputs(lambda v: int(v["obstacles_revision"]) >= 50)  # the burst is under way
        mark = io.trajectories.mark()
        response = wait_future(io.plan_async())
        during = len(sent)
        moved = list(paper5.query.start)
        moved[0] += 0.2
        io.set_start(moved)  # joint states are still taken, the burst going on
        assert thread.is_alive() and len(sent) > during
    finally:
        stop.set()
        thread.join()
    last = sent[-1]
    print(f"\nburst: {last} obstacle updates; the plan answered after {during}")

    assert response.success, response.message
    match = ANSWER_SET.search(response.message)
    assert match, response.message
    stamp = int(match.group(2))
    assert 1 <= stamp <= during
    # the trajectory is for that one obstacle set, and the start the request saw
    scene = Scene(paper5.scene.arm, paper5.scene.obstacles
                  + (polygon_obstacle(burst_obstacle(stamp)),))
    positions = trajectory_positions(io.trajectories.wait_for(after=mark))
    np.testing.assert_allclose(positions[0], paper5.query.start, atol=1e-12)
    report = check_trajectory(scene, paper5.query, positions)
    assert report.ok, report.detail
    planning = io.diagnostics.wait_for(lambda a: any(
        s.name.endswith(": planning") and diagnostic_values(s).get("obstacles_revision")
        == match.group(1) for s in a.status))
    values = next(diagnostic_values(s) for s in planning.status if s.name.endswith(": planning"))
    assert values["obstacles_stamp"] == f"{stamp}.000000000"

    # the final state is the last update
    final = io.inputs(lambda v: v["obstacles_stamp"] == f"{last}.000000000", timeout=30)
    assert final["dynamic_obstacles"] == "1"
    markers = io.markers.wait_for(lambda m: dynamic_rings(m) and np.allclose(
        dynamic_rings(m)[0][:4], burst_obstacle(last)), timeout=30)
    assert len(dynamic_rings(markers)) == 1
    after = io.plan()
    assert after.success and ANSWER_SET.search(after.message).group(2) == str(last)
    io.start = None  # the next tests' nodes share joint_states


def set_atomically(io: PlannerIO, **values):
    request = SetParametersAtomically.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    result = io.probe.call(SetParametersAtomically, io.name("set_parameters_atomically"),
                           request).result
    assert result.successful, result.reason


def test_a_problem_too_large_for_planning_timeout_answers_unknown(start_node, ros_install,
                                                                  probe, paper5):
    start_node(installed_config(ros_install, "paper_5r.yaml"), node_name="slow_planner",
               planning_timeout=3.0, **FINE)
    io = PlannerIO(probe, JOINTS_5R, node="/slow_planner")
    try:
        check_a_problem_too_large(io, paper5)
    finally:
        io.start = None  # the next tests' nodes share joint_states


def check_a_problem_too_large(io: PlannerIO, paper5) -> None:
    io.set_start(paper5.query.start)
    mark = io.infeasibility.mark()
    future = io.plan_async()
    moved = list(paper5.query.start)
    moved[0] += 0.2
    io.set_start(moved)
    in_flight = not future.done()
    response = wait_future(future)
    if not response.success:
        # the core could not build these stages within planning_timeout (3 s): the joint state
        # above was taken while the plan ran
        assert in_flight, "the joint state should be taken while the plan runs"
        assert response.message.startswith("unknown"), response.message
        status = io.infeasibility.wait_for(lambda s: diagnostic_values(s)["reason"] == "timeout",
                                           after=mark)
        if "planning_timeout (3 s)" in response.message:
            # the last resort: the node stopped the planning process, and says where it was
            assert "reached: building the stage workspaces" in response.message
            assert diagnostic_values(status)["reached"].startswith("building the stage workspaces")
        else:
            # the core stopped its stages at the deadline and says what it had built
            assert "time ran out" in response.message, response.message
    else:
        # the markers build these stages one lift per job and the request went before the
        # next lift: its cheap searches answered without them, verified and in time
        assert response.message.startswith("feasible"), response.message

    set_atomically(io, planning_timeout=10.0, **COARSE)
    io.set_start(paper5.query.start)
    response = io.plan()
    assert response.success, response.message


def test_two_hundred_plans_in_a_row_agree_and_memory_stays_flat(start_node, ros_install,
                                                                probe, paper3):
    node = start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="busy_planner")
    io = PlannerIO(probe, JOINTS_3R, node="/busy_planner")
    io.set_start(paper3.query.start)
    for _ in range(5):  # caches and allocator pools fill up first
        assert io.plan().success
    worker = planning_process_pid(node.process.pid)
    before = {"node": rss_kib(node.process.pid), "planning process": rss_kib(worker)}
    mark = io.trajectories.mark()
    messages = [io.plan() for _ in range(200)]
    after = {"node": rss_kib(node.process.pid), "planning process": rss_kib(worker)}
    print("\nresident memory (KiB) before / after 200 calls: " + ", ".join(
        f"{name} {before[name]} / {after[name]} ({after[name] - before[name]:+d})"
        for name in before))

    failed = [m.message for m in messages if not m.success]
    assert not failed, failed[:3]
    trajectories = [trajectory_positions(io.trajectories.wait_for(after=mark + i))
                    for i in range(200)]
    distinct = {t.tobytes(): t for t in trajectories}
    print(f"{len(distinct)} distinct trajectories among 200")
    for positions in distinct.values():
        np.testing.assert_allclose(positions[0], paper3.query.start, atol=1e-12)
        report = check_trajectory(paper3.scene, paper3.query, positions)
        assert report.ok, report.detail
    assert planning_process_pid(node.process.pid) == worker, "the planning process was replaced"
    for name in before:
        assert after[name] - before[name] < 20 * 1024, f"{name} grew: {before} -> {after}"
