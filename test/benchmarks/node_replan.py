"""Topic-driven replanning latency over real DDS, with a client node.

Starts the venv's ``fibration_node`` on config/paper_5r.yaml with auto_replan, in a domain of its
own, waits until it offers ~/plan (its planning process ready), and prints:
- the first trajectory: from the first joint state to the trajectory (the node's first plan);
- a small square moved every --period s between two places far from the trajectory (both
  checked clear of it by the independent checker), --moves times: from each obstacle message to
  the node's answer for it (the kept-trajectory status naming that obstacle revision, or a new
  trajectory), median and worst;
- a square dropped across the current trajectory (a place where a detour exists, asked of the
  core in-process first), --cuts times: from the message to the warning and to the new
  trajectory, which the independent checker must accept against the node's obstacle set;
  and where that time went, from the node's log line for each automatic replan: DDS and the
  input callback (message -> the change's snapshot, and the publication -> its arrival), the
  wait for the worker, the re-check of the old trajectory (the warning), the plan job, and
  within it the core's steps (update_obstacles, the repair, shortcut, verification, the
  planning process's own check of the timed trajectory); the first cut after the start also
  on its own;
- the arm put off its trajectory (a joint state elsewhere, --jumps times): from the joint
  state to the new trajectory, a plan from scratch as the first one was.

The client subscribes to ~/markers as RViz would (the node builds its pictures, stage
workspaces included, only for a subscriber); --no-markers leaves it unsubscribed. The client
collects its own garbage only in the quiet spells between changes: a full collection of
everything it received held its GIL for 0.1-0.3 s, and fell between a message and the answer's
arrival.

    .venv/bin/python test/benchmarks/node_replan.py [--moves 20] [--cuts 5] [--jumps 5]
        [--period 0.5] [--timeout 5.0] [--no-markers]

Numbers are measured on whatever machine runs it, under whatever load it has: read them as such.
"""
from __future__ import annotations

import argparse
import gc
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

from ros_harness.planner_io import PlannerIO, diagnostic_values, square, trajectory_positions
from oracles.independent_checker import check_trajectory  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from ros_harness.blockers import blocker_on  # noqa: E402

from fibration_ros.core.scenario_file import load_scenario  # noqa: E402
from fibration_ros.core.scene import Query, Scene, polygon_obstacle  # noqa: E402

JOINTS = [f"joint{i}" for i in range(1, 6)]
MOVING, CUTTING = 7, 1
HALF = 0.08
CANDIDATES = [(2.6, 2.2), (2.4, 2.5), (-2.5, 2.3), (-2.3, 2.6), (2.8, -1.8), (3.0, -1.5)]
# where the arm is put off its trajectory: joint 1 turned this far from the scenario's start
JUMPS = (0.1, -0.1)


class Arrivals:
    """Messages of one subscription with their arrival times (time.monotonic). They are taken
    as bytes and deserialized when asked for, so an arrival's time is not the client's own
    work on it (a trajectory of 400 points takes it about 5 ms)."""

    def __init__(self, probe: Probe, msg_type, topic: str, qos):
        self.items: list = []   # [arrival, bytes or the message]
        self._type = msg_type
        self._condition = threading.Condition()
        probe.node.create_subscription(msg_type, topic, self._take, qos, raw=True)

    def _take(self, data: bytes) -> None:
        with self._condition:
            self.items.append([time.monotonic(), data])
            self._condition.notify_all()

    def _message(self, item):
        if isinstance(item[1], bytes):
            item[1] = deserialize_message(item[1], self._type)
        return item[1]

    def last(self):
        with self._condition:
            return self._message(self.items[-1])

    def first(self, predicate, since: float, timeout: float = 30.0):
        """(arrival, msg) of the first message after ``since`` satisfying predicate."""
        deadline = time.monotonic() + timeout
        with self._condition:
            while True:
                for item in self.items:
                    if item[0] >= since and predicate(self._message(item)):
                        return item[0], item[1]
                if time.monotonic() >= deadline:
                    return None, None
                self._condition.wait(deadline - time.monotonic())


def quiet(seconds: float) -> None:
    """A quiet spell: the client collects its garbage in it (automatic collection is off), so
    its own full collections, 0.1-0.3 s with every message it keeps, never fall between a
    message and its answer."""
    until = time.monotonic() + seconds
    gc.collect()
    time.sleep(max(0.0, until - time.monotonic()))


def scene_with(scenario, boxes) -> Scene:
    return Scene(scenario.scene.arm, scenario.scene.obstacles
                 + tuple(polygon_obstacle(b) for b in boxes))


def summary(values: list[float]) -> str:
    if not values:
        return "no answers"
    return (f"median {statistics.median(values) * 1000:.0f} ms, worst {max(values) * 1000:.0f} ms "
            f"over {len(values)}")


# the node's line for an automatic replan (ros/answer_timing.AnswerTiming.log_replan)
LATENCY_LINE = re.compile(r"automatic replan for obstacles revision (\d+): published (\d+) ms after "
                          r"the change \(waiting (\d+) ms, re-check (\d+) ms, plan (\d+) ms; in the "
                          r"planning process: ([^;]*); repair: ([^)]*)\)")


def breakdown(log_path: Path, answered: dict[int, float]) -> list[str]:
    """Medians and worst cases of each step of the automatic replans for the revisions in
    ``answered`` (revision -> message-to-trajectory seconds), from the node's log."""
    steps: dict[str, list[float]] = {}
    outcomes: dict[str, int] = {}
    for match in LATENCY_LINE.finditer(log_path.read_text()):
        revision = int(match.group(1))
        if revision not in answered:
            continue
        published, waiting, check, plan = (float(match.group(k)) / 1000 for k in range(2, 6))
        parts = {"DDS and callbacks (message -> snapshot, publication -> arrival)":
                 answered[revision] - published, "waiting for the worker": waiting,
                 "re-check (-> warning)": check, "plan job": plan}
        for part in match.group(6).split(", "):
            name, value = part.rsplit(" ", 2)[:2]
            parts[f"  core: {name}"] = float(value) / 1000
        for name, value in parts.items():
            steps.setdefault(name, []).append(value)
        outcomes[match.group(7)] = outcomes.get(match.group(7), 0) + 1
    if not steps:
        return ["  (no breakdown: the node logged no automatic replan lines)"]
    return [f"  {name}: {summary(values)}" for name, values in steps.items()] \
        + [f"  repair outcomes: {outcomes}"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=20)
    parser.add_argument("--cuts", type=int, default=5)
    parser.add_argument("--jumps", type=int, default=5)
    parser.add_argument("--period", type=float, default=0.5, help="s between far moves")
    parser.add_argument("--timeout", type=float, default=5.0,
                        help="the node's planning_timeout (the first plan is cold)")
    parser.add_argument("--no-markers", action="store_true",
                        help="the client does not subscribe to ~/markers")
    options = parser.parse_args()
    from diagnostic_msgs.msg import DiagnosticStatus
    from domain_coordinator import domain_id as reserve
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_srvs.srv import Trigger
    from trajectory_msgs.msg import JointTrajectory

    gc.disable()   # see quiet()
    print(f"load average at the start: {os.getloadavg()[0]:.2f}; ~/markers "
          f"{'not ' if options.no_markers else ''}subscribed")

    scenario = load_scenario(REPO.parent / "shared" / "scenarios" / "paper_5r.yaml")
    with reserve() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        log_path = Path(f"/tmp/node_replan_{os.getpid()}.log")
        log = open(log_path, "w")
        executable = Path(sys.executable).parent / "fibration_node"
        launched = time.monotonic()
        node = subprocess.Popen([str(executable), "--ros-args", "--params-file",
                                 str(REPO / "config" / "paper_5r.yaml"),
                                 "-p", "auto_replan:=true", "-p",
                                 f"planning_timeout:={options.timeout}"],
                                env=env, stdout=log, stderr=subprocess.STDOUT)
        probe = Probe(domain)
        try:
            client = probe.node.create_client(Trigger, "/fibration_planner/plan")
            offered = client.wait_for_service(timeout_sec=120.0)
            probe.node.destroy_client(client)
            if not offered:
                print("the node did not offer ~/plan within 120 s")
                return 1
            print(f"node ready (~/plan offered) {time.monotonic() - launched:.2f} s after its "
                  "launch")
            # depth 10: a warning and the replan's OK close together both arrive (the node
            # keeps one for late joiners)
            latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            statuses = Arrivals(probe, DiagnosticStatus, "/fibration_planner/infeasibility",
                                latched)
            trajectories = Arrivals(probe, JointTrajectory, "/fibration_planner/trajectory", 10)
            io = PlannerIO(probe, JOINTS, markers=not options.no_markers)
            began = time.monotonic()
            io.start = list(scenario.query.start)
            io.publish_joint_state()
            arrival, first = trajectories.first(lambda m: True, began, timeout=120)
            if first is None:
                print("no first trajectory within 120 s")
                return 1
            print(f"first trajectory (the node's first plan): joint state -> trajectory "
                  f"{(arrival - began) * 1000:.0f} ms")
            current = trajectory_positions(first)
            places = [p for p in CANDIDATES if check_trajectory(
                scene_with(scenario, [square(*p, 2 * HALF)]), scenario.query, current).ok][:2]
            quiet(1.0)

            revision, far, kinds = 0, [], {"kept": 0, "new trajectory": 0}
            for k in range(options.moves):
                sent = time.monotonic()
                io.obstacle(MOVING, square(*places[k % 2], HALF))
                revision += 1
                kept_at, _ = statuses.first(
                    lambda s, r=revision: diagnostic_values(s).get("verified_for_revision")
                    == str(r), sent, timeout=10)
                new_at, _ = trajectories.first(lambda m: True, sent, timeout=0.0)
                answers = [(t, kind) for t, kind in ((kept_at, "kept"),
                                                     (new_at, "new trajectory")) if t]
                if answers:
                    at, kind = min(answers)
                    far.append(at - sent)
                    kinds[kind] += 1
                quiet(sent + options.period - time.monotonic())
            placed = {MOVING: square(*places[(options.moves - 1) % 2], HALF)}
            print(f"far obstacle moved every {options.period:g} s: message -> answer "
                  f"{summary(far)} ({kinds}; {options.moves - len(far)} unanswered)")

            warned, detoured, rejected, no_place, answered = [], [], 0, 0, {}
            for _ in range(options.cuts):
                current = trajectory_positions(trajectories.last())
                query = Query(tuple(io.start), scenario.query.goal, scenario.query.goal_tolerance)
                try:
                    box = blocker_on(current, scene_with(scenario, placed.values()), query)
                except AssertionError:  # no place on this path leaves a detour
                    no_place += 1
                    continue
                quiet(0.5)  # a quiet spell before the change, as in the far case
                sent = time.monotonic()
                io.obstacle(CUTTING, box)
                revision += 1
                warn_at, _ = statuses.first(lambda s: s.level == DiagnosticStatus.WARN, sent)
                new_at, new = trajectories.first(lambda m: True, sent)
                if warn_at:
                    warned.append(warn_at - sent)
                placed[CUTTING] = box
                if new is not None:
                    report = check_trajectory(scene_with(scenario, placed.values()), query,
                                              trajectory_positions(new))
                    rejected += not report.ok
                    detoured.append(new_at - sent)
                    answered[revision] = new_at - sent
                # remove it again: the detour stays valid, so that is a kept answer
                quiet(0.5)
                sent = time.monotonic()
                io.obstacle(CUTTING, [])
                revision += 1
                del placed[CUTTING]
                statuses.first(lambda s, r=revision: diagnostic_values(s).get(
                    "obstacles_revision") == str(r), sent, timeout=30)
            print(f"cutting obstacle: message -> warning {summary(warned)}; message -> new "
                  f"trajectory {summary(detoured)} ({rejected} rejected by the independent "
                  f"checker; {no_place} paths without a place for one)")
            if warned and detoured:
                print(f"  the first cut after the start: warning {warned[0] * 1000:.0f} ms, new "
                      f"trajectory {detoured[0] * 1000:.0f} ms")

            jumped, unanswered = [], 0
            for k in range(options.jumps):
                quiet(0.5)
                jump = list(scenario.query.start)
                jump[0] += JUMPS[k % len(JUMPS)]
                sent = time.monotonic()
                io.start = jump   # one assignment: the stream's thread reads it
                io.publish_joint_state()
                new_at, _ = trajectories.first(lambda m: True, sent, timeout=30)
                if new_at is None:
                    unanswered += 1
                else:
                    jumped.append(new_at - sent)
            print(f"arm put off its trajectory: joint state -> new trajectory {summary(jumped)} "
                  f"({unanswered} without a trajectory)")
            log.flush()
            time.sleep(0.5)  # the node's last lines reach its log
            print("where the new trajectory's time went:")
            print("\n".join(breakdown(log_path, answered)))
            print(f"load average at the end: {os.getloadavg()[0]:.2f}")
        finally:
            probe.close()
            node.send_signal(signal.SIGINT)
            node.wait(timeout=15)
    return 0


if __name__ == "__main__":
    sys.exit(main())
