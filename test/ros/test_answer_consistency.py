"""A caller is told what was published: the real node over DDS under concurrent calls from fresh
clients and planning-process kills."""
from __future__ import annotations

import os
import signal
import threading
import time

from ros_harness.dds import fresh_call
from ros_harness.node_process import installed_config, planning_process_pid
from ros_harness.planner_io import PlannerIO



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
