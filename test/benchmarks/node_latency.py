"""What the node adds to a plan: a warm ~/plan over DDS against the same queries planned
in-process (the target: the node within 1.5x a warm planner in one process).

Starts the venv's ``fibration_node`` on config/paper_5r.yaml (at debug level for the node's
logger, so it logs where each answer's time went) in a domain of its own, streams the scenario's
start as the joint state, waits for the first answer (the planning process warm after it), then
makes --calls sequential ~/plan calls with one client and times each from the call to its
response: with the same seed each time (the node gives the very same inputs' decided answer
again, so these calls agree), from --calls other starts (the scenario's start moved by up to
0.15 rad per joint, clear of the obstacles by 1 cm; the joint state stream moves there and the
node reports it before the call: each call plans), and with seed k for call k (set with ``ros2
param set``'s service before the call, and waited for: each call plans).
Then, in this process (its kernels prepared first, not timed), plans the same starts with one
warm planner (the target's comparison), and the seeds' query with a fresh FibrationPlanner each
(stage workspaces built anew), and prints medians and worst cases, the ratios, and the medians
of the node's own breakdown (``plan timing:`` debug lines: waiting for the worker, the plan
job, the core's share of it, publishing, until the caller's future was set).

    .venv/bin/python test/benchmarks/node_latency.py [--calls 25] [--timeout 5.0]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import inspect
import os
import re
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from ros_harness.dds import Probe

from ros_harness.planner_io import PlannerIO

from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Query  # noqa: E402
from fibration_ros.planner import FibrationPlanner, Resolution, prepare_search  # noqa: E402

JOINTS = [f"joint{i}" for i in range(1, 6)]
# the node's debug line for each answer (answers.Answers.plan)
TIMING_LINE = re.compile(r"plan timing: (.*)$", re.M)


def summary(values: list[float]) -> str:
    return (f"median {statistics.median(values) * 1000:.0f} ms, worst {max(values) * 1000:.0f} ms "
            f"over {len(values)}")


def call(client, timeout: float = 30.0):
    from std_srvs.srv import Trigger

    done = threading.Event()
    began = time.monotonic()
    future = client.call_async(Trigger.Request())
    future.add_done_callback(lambda _: done.set())
    if not done.wait(timeout):
        return None, time.monotonic() - began
    return future.result(), time.monotonic() - began


PART = re.compile(r"^(.*?) ([\d.]+) ms")


def node_breakdown(log: str) -> list[str]:
    steps: dict[str, list[float]] = {}
    for match in TIMING_LINE.finditer(log):
        for part in match.group(1).split(", "):
            found = PART.match(part)
            if found:
                steps.setdefault(found.group(1), []).append(float(found.group(2)))
    return [f"  {name}: median {statistics.median(v):.1f} ms, worst {max(v):.1f} ms"
            for name, v in steps.items()]


def calls(client, io, count: int) -> tuple[list[float], list[int]]:
    times, points = [], []
    for _ in range(count):
        mark = io.trajectories.mark()
        response, seconds = call(client)
        if response is None or not response.success:
            print(f"  not feasible: {response.message if response else 'no answer'}")
            continue
        times.append(seconds)
        points.append(len(io.trajectories.wait_for(after=mark, timeout=5.0).points))
    return times, points


def other_starts(scene, start, count: int) -> list[tuple[float, ...]]:
    """``count`` starts near ``start`` (up to 0.15 rad per joint), each clear by 1 cm."""
    import numpy as np
    from fibration_ros.core.verify import ArmChecker

    checker, rng, starts = ArmChecker(scene), np.random.default_rng(0), []
    while len(starts) < count:
        q = np.asarray(start) + rng.uniform(-0.15, 0.15, len(start))
        if float(checker.link_clearances(q).min()) > 0.01:
            starts.append(tuple(float(v) for v in q))
    return starts


def start_calls(client, io, starts) -> tuple[list[float], list[int]]:
    """One ~/plan from each start, once the node reports it as its start."""
    times, points = [], []
    for start in starts:
        io.set_start(start)
        t, p = calls(client, io, 1)
        times += t
        points += p
    return times, points


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=25)
    parser.add_argument("--timeout", type=float, default=5.0, help="the node's planning_timeout")
    options = parser.parse_args()
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger
    from domain_coordinator import domain_id as reserve

    scenario = load_scenario(REPO / "config" / "paper_5r_scenario.yaml")
    query = Query(scenario.query.start, (-2.2, -1.6), 0.02)   # config/paper_5r.yaml's goal
    starts = other_starts(scenario.scene, query.start, options.calls)
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    with reserve() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        log_path = Path(f"/tmp/node_latency_{os.getpid()}.log")
        log = open(log_path, "w")
        node = subprocess.Popen([str(Path(sys.executable).parent / "fibration_node"),
                                 "--ros-args", "--params-file", str(REPO / "config" / "paper_5r.yaml"),
                                 "-p", f"planning_timeout:={options.timeout}",
                                 "--log-level", "fibration_planner:=debug"],
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        probe = Probe(domain)
        try:
            io = PlannerIO(probe, JOINTS)
            io.set_start(query.start)
            client = probe.node.create_client(Trigger, "/fibration_planner/plan")
            if not client.wait_for_service(timeout_sec=180.0):
                print("~/plan was not offered within 180 s")
                return 1
            first, seconds = call(client, 60.0)
            print(f"first call (the planning process's planner cold): {seconds * 1000:.0f} ms: "
                  f"{first.message if first else 'no answer'}")
            same, same_points = calls(client, io, options.calls)
            print(f"node ~/plan, the same inputs and seed each call: {summary(same)} "
                  f"(trajectory points {sorted(set(same_points))})")
            # seed 0, as the warm planner in this process below
            moved, moved_points = start_calls(client, io, starts)
            print(f"node ~/plan over DDS, warm, sequential, call k from start k (each plans): "
                  f"{summary(moved)} (trajectory points {min(moved_points)}-{max(moved_points)})")
            io.set_start(query.start)
            setter = probe.node.create_client(SetParameters, "/fibration_planner/set_parameters")
            assert setter.wait_for_service(timeout_sec=10.0)
            times, points = [], []
            for seed in range(1, options.calls + 1):
                request = SetParameters.Request(parameters=[
                    Parameter("seed", value=seed).to_parameter_msg()])
                done = threading.Event()
                setter.call_async(request).add_done_callback(lambda _: done.set())
                done.wait(10.0)
                # the settings change's background work (no stage to build; the markers
                # again, which rclpy converts holding the GIL for 0.2-0.5 s) ends first
                time.sleep(1.0)
                t, p = calls(client, io, 1)
                times += t
                points += p
            print(f"node ~/plan over DDS, warm, sequential, seed k for call k (each plans): "
                  f"{summary(times)} (trajectory points {min(points)}-{max(points)})")
            log.flush()
            time.sleep(0.3)
            lines = node_breakdown(log_path.read_text())
            if lines:
                print("in the node (medians of its 'plan timing' debug lines):")
                print("\n".join(lines))
        finally:
            probe.close()
            node.send_signal(signal.SIGINT)
            node.wait(timeout=15)
    prepare_search()
    local = []
    # (a planner from before the seed argument plans with its fixed seed: for before/after runs)
    seeded = "seed" in inspect.signature(FibrationPlanner.plan).parameters
    for seed in range(1, options.calls + 1):
        began = time.perf_counter()
        result = FibrationPlanner(scenario.scene, Resolution()).plan(
            query, time_budget=options.timeout, max_joint_velocity=1.0, max_joint_acceleration=2.0,
            **({"seed": seed} if seeded else {}))
        local.append(time.perf_counter() - began)
        assert result.trajectory is not None, result.message
    print(f"in-process, fresh planner each: {summary(local)}")
    print(f"ratio node / in-process (seeds): median {statistics.median(times) / statistics.median(local):.1f}x, "
          f"worst {max(times) / max(local):.1f}x")
    warm = FibrationPlanner(scenario.scene, Resolution())
    warm.plan(query, time_budget=options.timeout, max_joint_velocity=1.0, max_joint_acceleration=2.0)
    in_process = []
    for start in starts:
        began = time.perf_counter()
        result = warm.plan(Query(start, query.goal, query.goal_tolerance), time_budget=options.timeout,
                           max_joint_velocity=1.0, max_joint_acceleration=2.0)
        if result.trajectory is not None:
            in_process.append(time.perf_counter() - began)
    print(f"in-process, one warm planner, the same starts: {summary(in_process)}")
    print(f"ratio node / in-process (starts, the target's): median "
          f"{statistics.median(moved) / statistics.median(in_process):.2f}x, "
          f"worst {max(moved) / max(in_process):.2f}x")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
