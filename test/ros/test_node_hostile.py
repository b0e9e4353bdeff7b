"""Hostile and careless clients over real DDS: files the node must not read, bursts of calls,
oversized polygons, costly parameter changes, refusal floods.

Bounds on answer times are the node's contract (planning_timeout plus its grace); the margins
here are wider than the benchmark's bars (test/benchmarks/node_hostile.py prints the real
numbers), as the tests run on a loaded machine.
"""
from __future__ import annotations

import json
import os
import threading
import time

import numpy as np
import pytest
from ros_harness.dds import Probe
from ros_harness.node_process import JOINTS_5R, installed_config
from ros_harness.planner_io import PlannerIO
from geometry_msgs.msg import Point32, PolygonInstanceStamped
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

# paper_5r's first plan in a fresh planning process takes 1-3 s on a 2-core test machine
PLANNING_TIMEOUT = 6.0
# the node's own grace beyond planning_timeout is 1 s; the rest is for a loaded test machine
MARGIN_S = 3.0


@pytest.fixture(scope="module")
def node(start_node, ros_install):
    return start_node(installed_config(ros_install, "paper_5r.yaml"), node_name="guarded",
                      planning_timeout=PLANNING_TIMEOUT)


@pytest.fixture(scope="module")
def io(node, probe, paper5):
    io = PlannerIO(probe, JOINTS_5R, node="/guarded")
    io.set_start(paper5.query.start)
    return io


def set_parameter(io, name, value):
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    (result,) = io.probe.call(SetParameters, io.name("set_parameters"), request).results
    return result


def set_atomically(io, **values):
    request = SetParametersAtomically.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return io.probe.call(SetParametersAtomically, io.name("set_parameters_atomically"),
                         request).result


# --------------------------------------------------------------------------- files

def test_devices_and_fifos_are_refused_at_once(io, node, tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)  # opening it for reading would block until a writer came
    for path in ("/dev/zero", str(fifo), str(tmp_path)):
        began = time.monotonic()
        result = set_parameter(io, "obstacles_file", path)
        assert not result.successful
        assert "cannot read a scenario file there" in result.reason
        assert time.monotonic() - began < 5.0, path
    # the full reason goes to the node's console only
    assert "not a regular file" in node.output()
    assert io.plan().success


def test_a_file_larger_than_the_bound_is_refused(io, tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("obstacles: []\n" + "#" * 4096 + "\n")
    result = set_atomically(io, max_obstacles_file_bytes=2048, obstacles_file=str(big))
    assert not result.successful and "at most 2048 bytes" in result.reason


def test_package_paths_stay_inside_the_package(io, node, ros_install, scenarios):
    share = ros_install.prefix / "share" / "fibration_ros"
    climbs = "package://fibration_ros/" + "../" * len(share.parts)
    reasons = {}
    for name, target in (("existing", "etc/passwd"), ("missing", "etc/no_such_file")):
        result = set_parameter(io, "obstacles_file", climbs + target)
        assert not result.successful
        reasons[name] = result.reason.replace(target, "X")
    assert reasons["existing"] == reasons["missing"]  # no oracle of which files exist

    link = share / "config" / "outside.yaml"  # a link inside the share, leading out
    link.symlink_to(scenarios / "paper_5r.yaml")
    try:
        result = set_parameter(io, "obstacles_file", "package://fibration_ros/config/outside.yaml")
        assert not result.successful
        assert "cannot read a scenario file there" in result.reason
        assert "leads out of" in node.output()
    finally:
        link.unlink()
    inside = set_parameter(io, "obstacles_file",
                           "package://fibration_ros/config/paper_5r_scenario.yaml")
    assert inside.successful, inside.reason


# --------------------------------------------------------------------------- requests

def test_fifty_concurrent_calls_are_all_answered_by_one_plan(io, domain_id):
    callers = Probe(domain_id)  # a lean node: the io's one also takes the markers
    # Every response of a service reaches every client of it, which keeps its own: fifty
    # clients in one process with the default depth of 10 can lose theirs when the process
    # is slow (benchmarks/node_hostile.py measures that default); these keep 50.
    deep = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    try:
        clients = [callers.node.create_client(Trigger, io.name("plan"), qos_profile=deep)
                   for _ in range(50)]
        for client in clients:
            assert client.wait_for_service(timeout_sec=20.0)
        time.sleep(1.0)
        mark = io.trajectories.mark()
        futures = [client.call_async(Trigger.Request()) for client in clients]
        deadline = time.monotonic() + PLANNING_TIMEOUT + MARGIN_S + 2.0
        while not all(f.done() for f in futures) and time.monotonic() < deadline:
            time.sleep(0.02)
        answered = [f.result() for f in futures if f.done()]
        assert len(answered) == 50
        assert all(r.success for r in answered), {r.message for r in answered}
        assert len({r.message for r in answered}) == 1  # one plan, one answer for all
        time.sleep(0.5)
        assert io.trajectories.mark() - mark < 50  # not a plan per caller
    finally:
        callers.close()


def test_waiting_requests_are_answered_on_time_while_stages_build(io, paper5):
    # stages this fine take minutes: every request waits for them, none beyond its time
    result = set_atomically(io, base_grid=2048, lattice_cell=0.005, fiber_samples=1024)
    assert result.successful, result.reason
    time.sleep(0.5)  # the rebuild is under way
    sent, answers = {}, {}
    futures = []
    for i in range(20):  # each its own start: 20 distinct requests, beyond the bound of 16
        io.start = [paper5.query.start[0] + 0.01 * (i + 1)] + list(paper5.query.start[1:])
        time.sleep(0.1)  # two joint states: the node has the new start
        future = io.plan_async()
        sent[i] = time.monotonic()
        future.add_done_callback(lambda f, i=i: answers.setdefault(i, time.monotonic()))
        futures.append(future)
    deadline = time.monotonic() + PLANNING_TIMEOUT + MARGIN_S + 5.0
    while len(answers) < 20 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert len(answers) == 20
    messages = [f.result().message for f in futures]
    late = {i: answers[i] - sent[i] for i in answers if answers[i] - sent[i] > PLANNING_TIMEOUT + MARGIN_S}
    assert not late, late
    # the fine stages are built for the markers one lift per job, and every request goes
    # before the next lift: each is planned (its cheap searches need no stage) or, when a
    # lift it waits for overruns its time, answered unknown saying so; never busy for nothing
    assert all(m.startswith(("feasible", "unknown")) for m in messages), messages
    assert not any("no answer" in m for m in messages), messages
    # (unknown: the core stopped its stages at the deadline, or, the last resort, the node
    # stopped the planning process where it was)
    assert all(m.startswith("feasible") or "busy" in m or (m.startswith("unknown") and "time ran out" in m) or
               f"planning_timeout ({PLANNING_TIMEOUT:g} s); reached: building the stage workspaces" in m
               for m in messages), messages

    # back to coarse stages: a request preempts the fine rebuild and plans in time
    assert set_atomically(io, base_grid=256, lattice_cell=0.04, fiber_samples=64).successful
    io.set_start(paper5.query.start)
    began = time.monotonic()
    response = io.plan()
    assert time.monotonic() - began < PLANNING_TIMEOUT + MARGIN_S
    assert response.success, response.message


# --------------------------------------------------------------------------- inputs

def test_an_oversized_polygon_is_refused_and_the_inputs_keep_flowing(io, paper5):
    angles = np.linspace(0.0, 2 * np.pi, 200_000, endpoint=False)
    msg = PolygonInstanceStamped()
    msg.header.frame_id = "base_link"
    msg.polygon.id = 42
    msg.polygon.polygon.points = [Point32(x=float(3.0 + 0.1 * np.cos(a)),
                                          y=float(3.0 + 0.1 * np.sin(a))) for a in angles]
    mark = io.diagnostics.mark()
    io._obstacles.publish(msg)
    values = io.inputs(lambda v: "max_polygon_points" in v["problems"])
    assert "obstacle id 42 has 200000 points, more than max_polygon_points (4096)" \
        in values["problems"]
    assert values["dynamic_obstacles"] == "0"
    moved = list(paper5.query.start)
    moved[1] += 0.05
    io.set_start(moved)  # joint states are taken
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
              for m in io.diagnostics.messages[mark:]]
    assert max(np.diff(stamps)) < 2.5  # /diagnostics went on at about 1 Hz
    assert io.plan().success
    io.set_start(paper5.query.start)


def test_a_polygon_at_the_bound_is_taken(io):
    angles = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    io.obstacle(43, [(3.0 + 0.1 * np.cos(a), 3.0 + 0.1 * np.sin(a)) for a in angles])
    io.inputs(lambda v: v["dynamic_obstacles"] == "1")
    io.obstacle(43, [])
    io.inputs(lambda v: v["dynamic_obstacles"] == "0")


def test_a_burst_of_refused_ids_costs_a_log_line_not_one_per_id(io, node):
    before = node.output().count("needs at least 3 distinct points")
    for i in range(500):
        io.obstacle(7000 + i, [(0.0, 0.0), (1.0, 0.0)])
    values = io.inputs(lambda v: "id 7499" in v["problems"], timeout=30)
    assert json.loads(values["refused_messages"])["obstacles"] >= 500
    lines = node.output().count("needs at least 3 distinct points") - before
    assert 1 <= lines <= 2, lines


def test_sigint_stops_the_node_within_a_second_or_so(start_node, ros_install, probe):
    node = start_node(installed_config(ros_install, "paper_5r.yaml"), node_name="stopped")
    threading.Event().wait(1.0)
    began = time.monotonic()
    code = node.stop()
    assert code == 0
    assert time.monotonic() - began < 1.0 + MARGIN_S
