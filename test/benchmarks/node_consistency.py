"""Every ~/plan answer consistent with what was published, under stress.

Starts the venv's ``fibration_node`` (config/paper_3r.yaml unless --config) in a domain of its
own and runs --rounds rounds; each round moves the streamed start a little (a start of its own,
so every trajectory on ~/trajectory names its round by its first point), then calls ~/plan
either once or --concurrent times at once, every call from a fresh client node. Every
--kill-every-th round kills the planning process (SIGKILL) before its calls, and every
--kill-during-th round kills it while its calls are in flight (after a random delay of up to
0.3 s), so the node restarts it under its callers.

A round is inconsistent when a caller was told feasible and no trajectory from its start went
out, or when one went out and none of its callers was told feasible (told unknown about a
trajectory that went out: the race this guards). An answer is late when it came more than
planning_timeout + 1 s + --prepare-allowance s after its call (a killed process's successor
prepares its kernels meanwhile, which the node does not charge to the call; the allowance
covers loading them from numba's cache on a loaded machine). Also counted: answers of the
node's last-resort guard (``busy: no answer``), which should never be needed.

    .venv/bin/python test/benchmarks/node_consistency.py [--rounds 120] [--concurrent 4]
        [--kill-every 5] [--kill-during 7] [--timeout 5.0]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import os
import random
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

from ros_harness.dds import Probe, fresh_call

from ros_harness.node_process import planning_process_pid

from ros_harness.planner_io import PlannerIO

from fibration_ros.core.scenario_file import load_scenario  # noqa: E402



def kill_planning_process(node_pid: int) -> bool:
    try:
        os.kill(planning_process_pid(node_pid), signal.SIGKILL)
        return True
    except (AssertionError, ProcessLookupError):
        return False   # none now (being restarted)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="paper_3r")
    parser.add_argument("--rounds", type=int, default=120)
    parser.add_argument("--concurrent", type=int, default=4)
    parser.add_argument("--kill-every", type=int, default=5)
    parser.add_argument("--kill-during", type=int, default=7)
    parser.add_argument("--timeout", type=float, default=5.0, help="the node's planning_timeout")
    parser.add_argument("--prepare-allowance", type=float, default=6.0)
    parser.add_argument("--seed", type=int, default=1)
    options = parser.parse_args()
    from domain_coordinator import domain_id as reserve
    from trajectory_msgs.msg import JointTrajectory

    rng = random.Random(options.seed)
    scenario = load_scenario(REPO / "config" / f"{options.config}_scenario.yaml")
    joints = list(scenario.scene.arm.joint_names)
    late_after = options.timeout + 1.0 + options.prepare_allowance
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    with reserve() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        log_path = Path(f"/tmp/node_consistency_{os.getpid()}.log")
        log = open(log_path, "w")
        node = subprocess.Popen([str(Path(sys.executable).parent / "fibration_node"),
                                 "--ros-args", "--params-file",
                                 str(REPO / "config" / f"{options.config}.yaml"),
                                 "-p", f"planning_timeout:={options.timeout}",
                                 "--log-level", "fibration_planner:=debug"],
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        probe = Probe(domain)
        published: list[tuple] = []   # first points of the trajectories that went out
        lock = threading.Lock()

        def on_trajectory(msg) -> None:
            with lock:
                published.append(tuple(msg.points[0].positions))

        probe.node.create_subscription(JointTrajectory, "/fibration_planner/trajectory",
                                       on_trajectory, 100)
        rounds, times, kills = [], [], 0
        guard = late = unanswered = 0
        try:
            io = PlannerIO(probe, joints)
            io.set_start(scenario.query.start)
            index = 0
            for k in range(options.rounds):
                start = [scenario.query.start[0] + 1e-4 * (k + 1), *scenario.query.start[1:]]
                io.start = start
                time.sleep(0.15)   # a few joint states at 20 Hz: the node has this start
                if options.kill_every and k % options.kill_every == options.kill_every - 1:
                    kills += kill_planning_process(node.pid)
                killer = None
                if options.kill_during and k % options.kill_during == options.kill_during - 1:
                    delay = rng.uniform(0.0, 0.3)

                    def kill_later(delay=delay):
                        nonlocal kills
                        time.sleep(delay)
                        kills += kill_planning_process(node.pid)
                    killer = threading.Thread(target=kill_later)
                    killer.start()
                count = options.concurrent if k % 2 else 1
                answers: list = [None] * count

                def one(i: int, index: int) -> None:
                    answers[i] = fresh_call(probe, index, late_after + 30.0, prefix="stress_client")
                threads = [threading.Thread(target=one, args=(i, index + i)) for i in range(count)]
                index += count
                for thread in threads:
                    thread.start()
                for thread in threads:
                    thread.join()
                if killer is not None:
                    killer.join()
                rounds.append((tuple(start), answers))
                for response, seconds in answers:
                    if response is None:
                        unanswered += 1
                        continue
                    times.append(seconds)
                    late += seconds > late_after
                    guard += "busy: no answer" in response.message
            time.sleep(1.0)   # the last trajectories arrive
        finally:
            probe.close()
            node.send_signal(signal.SIGINT)
            node.wait(timeout=15)

    def went_out(start) -> bool:
        return any(len(p) == len(start) and max(abs(a - b) for a, b in zip(p, start)) < 1e-9
                   for p in published)

    inconsistent, told = 0, {"feasible": 0, "infeasible": 0, "unknown": 0}
    for start, answers in rounds:
        feasible = [r for r, _ in answers if r is not None and r.success]
        for response, _ in answers:
            if response is not None:
                told[response.message.split(":")[0].split(" ")[0]] = \
                    told.get(response.message.split(":")[0].split(" ")[0], 0) + 1
        out = went_out(start)
        if bool(feasible) != out:
            inconsistent += 1
            print(f"  inconsistent round, start {start}: {len(feasible)} told feasible, "
                  f"trajectory {'published' if out else 'not published'}; "
                  f"{[r.message[:90] if r else None for r, _ in answers]}")
    calls = sum(len(a) for _, a in rounds)
    print(f"{calls} calls in {len(rounds)} rounds (sequential and {options.concurrent} at once, "
          f"each from a fresh client node), {kills} planning-process kills")
    print(f"answers: {told}; answer time median {statistics.median(times):.2f} s, "
          f"worst {max(times):.2f} s")
    print(f"inconsistent rounds: {inconsistent}; late answers (> {late_after:g} s): {late}; "
          f"the node's guard answered: {guard}; unanswered: {unanswered}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}; node log: {log_path}")
    return 0 if inconsistent == late == guard == unanswered == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
