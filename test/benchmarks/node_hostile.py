"""Hostile and careless clients against the running node, over real DDS.

Starts the venv's ``fibration_node`` on config/paper_5r.yaml in a domain of its own and prints:
- 50 concurrent ~/plan calls (identical inputs, then each with its own start): how many were
  answered, how many ``busy``, the slowest answer;
- obstacles_file = /dev/zero: time to the refusal and the node's memory growth;
- package:// paths leading out of the package, to an existing and to a missing file: the two
  refusals (they must read the same);
- a 200,000-point polygon: the longest gap between /diagnostics messages around it, and how
  long a ~/plan then takes against planning_timeout + 2 s;
- a costly parameter change (base_grid, fiber_samples raised) followed at once by ~/plan: the
  answer's delay against planning_timeout + 1.5 s;
- 2000 refused obstacle ids in a burst: how many log lines they cost;
- SIGINT: how long the node takes to exit.

    .venv/bin/python test/benchmarks/node_hostile.py [--timeout 3.0]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from ros_harness.dds import Probe

from ros_harness.node_process import rss_kib

from ros_harness.planner_io import PlannerIO

JOINTS = [f"joint{i}" for i in range(1, 6)]
START = [0.5, 0.6, 0.5, 0.4, 0.2]


def wait_all(futures, timeout: float) -> list:
    deadline = time.monotonic() + timeout
    while not all(f.done() for f in futures) and time.monotonic() < deadline:
        time.sleep(0.01)
    return [f.result() if f.done() else None for f in futures]


def concurrent_calls(probe: Probe, io: PlannerIO, count: int, distinct: bool,
                     timeout: float) -> str:
    """``count`` callers, each with its own client (default QoS), in a lean node of their own
    (the io's node also takes the big marker messages, which would slow their takes)."""
    from std_srvs.srv import Trigger

    clients = [probe.node.create_client(Trigger, io.name("plan")) for _ in range(count)]
    for client in clients:
        client.wait_for_service(timeout_sec=10.0)
    time.sleep(1.0)  # discovery of the request writers settles
    began = time.monotonic()
    futures, answered_at, sent_at = [], {}, {}
    for i, client in enumerate(clients):
        if distinct:
            io.start = [START[0] + 0.002 * i] + START[1:]
            time.sleep(0.06)  # the next joint state reaches the node first
        sent_at[i] = time.monotonic()
        future = client.call_async(Trigger.Request())
        future.add_done_callback(lambda f, i=i: answered_at.setdefault(i, time.monotonic()))
        futures.append(future)
    results = wait_all(futures, timeout)
    io.start = list(START)
    answered = [r for r in results if r is not None]
    busy = sum("busy" in r.message for r in answered)
    slowest = max((answered_at[i] - sent_at[i] for i in answered_at), default=0.0)
    span = max(answered_at.values(), default=began) - began
    for client in clients:
        probe.node.destroy_client(client)
    kinds = sorted({r.message.split(":")[0] + (": busy" if "busy" in r.message else "")
                    for r in answered})
    return (f"{len(answered)}/{count} answered ({busy} busy; {kinds}), slowest answer "
            f"{slowest:.2f} s after its call, the last {span:.2f} s after the first call")


def set_params(probe: Probe, io: PlannerIO, **values):
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.parameter import Parameter

    request = SetParametersAtomically.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return probe.call(SetParametersAtomically, io.name("set_parameters_atomically"), request,
                      timeout=60).result


def timed_plan(io: PlannerIO) -> tuple[float, str]:
    began = time.monotonic()
    response = io.plan()
    return time.monotonic() - began, response.message


def diagnostics_gap(io: PlannerIO, since: int) -> float:
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
              for m in io.diagnostics.messages[since:]]
    return max((b - a for a, b in zip(stamps, stamps[1:])), default=float("nan"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=3.0, help="planning_timeout (s)")
    options = parser.parse_args()
    from domain_coordinator import domain_id as reserve

    with reserve() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        log = open("/tmp/node_hostile.log", "w")
        executable = Path(sys.executable).parent / "fibration_node"
        node = subprocess.Popen([str(executable), "--ros-args", "--params-file",
                                 str(REPO / "config" / "paper_5r.yaml"), "-p",
                                 f"planning_timeout:={options.timeout}"],
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        probe = Probe(domain)
        try:
            io = PlannerIO(probe, JOINTS)
            io.set_start(START)
            print(f"warm-up plan: {timed_plan(io)[0]:.2f} s")
            callers = Probe(domain)
            try:
                print("50 concurrent ~/plan calls, identical inputs: "
                      + concurrent_calls(callers, io, 50, False, 120.0))
                print("50 concurrent ~/plan calls, each with its own start: "
                      + concurrent_calls(callers, io, 50, True, 120.0))
            finally:
                callers.close()

            before = rss_kib(node.pid)
            began = time.monotonic()
            result = set_params(probe, io, obstacles_file="/dev/zero")
            print(f"obstacles_file=/dev/zero: refused={not result.successful} after "
                  f"{time.monotonic() - began:.3f} s, memory growth "
                  f"{(rss_kib(node.pid) - before) / 1024:.1f} MB; reason: {result.reason}")
            outside = [set_params(probe, io, obstacles_file=path).reason for path in
                       ("package://fibration_ros/../../../../etc/passwd",
                        "package://fibration_ros/../../../../etc/no_such_file")]
            print(f"package:// escape, existing vs missing file: "
                  f"{'same' if outside[0].replace('passwd', 'X') == outside[1].replace('no_such_file', 'X') else 'DIFFERENT'} "
                  f"refusals: {outside[0]!r}")

            from geometry_msgs.msg import Point32, PolygonInstanceStamped
            import numpy as np
            angles = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
            msg = PolygonInstanceStamped()
            msg.header.frame_id = "base_link"
            msg.polygon.id = 99
            msg.polygon.polygon.points = [Point32(x=float(3.0 + 0.1 * np.cos(a)),
                                                  y=float(3.0 + 0.1 * np.sin(a)))
                                          for a in angles]
            mark = io.diagnostics.mark()
            io._obstacles.publish(msg)
            latency, message = timed_plan(io)
            time.sleep(2.5)
            print(f"200k-point polygon: longest /diagnostics gap {diagnostics_gap(io, mark):.2f} s;"
                  f" ~/plan answered in {latency:.2f} s (bar {options.timeout + 2:.1f} s): "
                  f"{message[:60]}")
            problems = io.inputs(lambda v: True)["problems"]
            print(f"   its refusal: {problems[:120]}")

            result = set_params(probe, io, base_grid=1024, fiber_samples=512)
            time.sleep(0.3)  # the rebuild has started
            latency, message = timed_plan(io)
            print(f"costly parameter change (base_grid 1024, fiber_samples 512), then ~/plan: "
                  f"answered in {latency:.2f} s (bar {options.timeout + 1.5:.1f} s): "
                  f"{message[:70]}")
            set_params(probe, io, base_grid=256, fiber_samples=64)

            lines_before = open("/tmp/node_hostile.log").read().count("ignored obstacle")
            for i in range(2000):
                io.obstacle(5000 + i, [(0, 0), (1, 0)])  # refused: two points
            time.sleep(3.0)
            lines = open("/tmp/node_hostile.log").read().count("ignored obstacle") - lines_before
            print(f"2000 refused obstacle ids: {lines} log lines")
        finally:
            probe.close()
            began = time.monotonic()
            node.send_signal(signal.SIGINT)
            try:
                node.wait(timeout=15)
                print(f"SIGINT: exited after {time.monotonic() - began:.2f} s "
                      f"(code {node.returncode})")
            except subprocess.TimeoutExpired:
                node.kill()
                print("SIGINT: did not exit within 15 s (killed)")
            log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
