"""A caller is told what was published: the scheduler's claim protocol (fast, no DDS), and the
real node over DDS under concurrent calls from fresh clients and planning-process kills."""
from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import CancelledError

import pytest
from ros_harness.dds import fresh_call
from ros_harness.node_process import installed_config, planning_process_pid
from ros_harness.planner_io import PlannerIO

from fibration_ros.ros.scheduler import Scheduler, claim


class IdleCore:
    """Just what the scheduler asks of the planning process."""
    preparing = False
    reached = "idle"

    def preparation_clock(self) -> float:
        return 0.0

    def wait_ready(self) -> None:
        pass

    def close(self) -> None:
        pass

    def discard(self) -> None:
        pass


class Snap:
    """A snapshot as far as the scheduler looks at it."""

    def __init__(self, name: str, timeout: float = 5.0):
        self.scene, self.start, self.goal, self.name = name, (0.0,), (1.0, 0.0), name
        self.obstacles_revision, self.obstacles_stamp = 0, "none"
        self.settings = type("S", (), {"planning_timeout": timeout, "resolution": None})()


def test_a_future_claimed_for_publishing_cannot_be_given_up_and_a_cancelled_one_publishes_nothing():
    published, release, claimed = [], threading.Event(), threading.Event()

    def plan(snapshot, budget, claim):
        release.wait(5.0)
        if not claim():
            return None          # the caller gave up first: nothing goes out
        claimed.set()
        published.append(snapshot.name)
        time.sleep(0.3)          # publishing takes a while: the caller must wait for it
        return f"feasible {snapshot.name}"

    scheduler = Scheduler(IdleCore(), plan, lambda s, why: f"busy {why}",
                          lambda s, reached: "overdue")
    try:
        running = scheduler.request_plan(Snap("a"))
        waiting = scheduler.request_plan(Snap("b"))
        time.sleep(0.1)
        # a caller that gives up on a plan not yet claimed cancels it: nothing goes out for it
        assert waiting.cancel()
        release.set()
        assert claimed.wait(5.0)
        # claimed: its caller can no longer give up on it, and hears what went out
        assert not running.cancel()
        assert running.result(5.0) == "feasible a"
        time.sleep(0.2)
        assert published == ["a"]
        with pytest.raises(CancelledError):
            waiting.result(1.0)
        # a plan whose caller gave up while it ran publishes nothing either
        release.clear()
        claimed.clear()
        late = scheduler.request_plan(Snap("c"))
        time.sleep(0.1)
        assert late.cancel()
        release.set()
        time.sleep(0.3)
        assert published == ["a"] and not claimed.is_set()
    finally:
        scheduler.close()


def test_claim_is_idempotent_and_false_after_cancel():
    from concurrent.futures import Future

    future = Future()
    assert claim(future) and claim(future)
    assert not future.cancel()
    cancelled = Future()
    assert cancelled.cancel()
    assert not claim(cancelled)



def test_a_trajectory_goes_out_exactly_when_a_caller_is_told_success(start_node, ros_install,
                                                                      probe, paper):
    """Rounds of one or three calls (fresh clients), each from a start of its own, some with
    the planning process killed before or while they run: a round's trajectory went out iff
    one of its callers was told feasible."""
    from trajectory_msgs.msg import JointTrajectory

    node = start_node(installed_config(ros_install, "paper_3r.yaml"))
    published, lock = [], threading.Lock()

    def on_trajectory(msg):
        with lock:
            published.append(tuple(msg.points[0].positions))
    probe.node.create_subscription(JointTrajectory, "/fibration_planner/trajectory",
                                   on_trajectory, 100)
    io = PlannerIO(probe, ["joint1", "joint2", "joint3"])
    io.set_start(paper.query.start)
    rounds = []
    for k in range(12):
        start = [paper.query.start[0] + 1e-4 * (k + 1), *paper.query.start[1:]]
        io.start = start
        time.sleep(0.2)
        if k % 4 == 3:
            os.kill(planning_process_pid(node.process.pid), signal.SIGKILL)
        killer = None
        if k % 4 == 1:
            def kill_soon():
                time.sleep(0.05)
                try:
                    os.kill(planning_process_pid(node.process.pid), signal.SIGKILL)
                except (AssertionError, ProcessLookupError):
                    pass
            killer = threading.Thread(target=kill_soon)
            killer.start()
        answers = [None] * (3 if k % 2 else 1)

        def one(i, index):
            answers[i] = fresh_call(probe, index, prefix="consistency_client")[0]
        threads = [threading.Thread(target=one, args=(i, 10 * k + i)) for i in range(len(answers))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        if killer:
            killer.join()
        rounds.append((start, answers))
    time.sleep(1.0)
    for start, answers in rounds:
        assert all(r is not None for r in answers), f"a ~/plan call was not answered ({start})"
        out = any(max(abs(a - b) for a, b in zip(p, start)) < 1e-9 for p in published)
        told = [r.success for r in answers]
        assert any(told) == out, (start, [r.message for r in answers], out)
        assert not any("busy: no answer" in r.message for r in answers), [r.message for r in answers]
    assert sum(r.success for _, a in rounds for r in a) > 0
