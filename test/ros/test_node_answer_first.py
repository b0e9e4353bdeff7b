"""The caller first, then the pictures; and reproducible answers, in one node and across node
processes (real node over DDS)."""
from __future__ import annotations

import threading
import time

import numpy as np
from ros_harness.node_process import installed_config
from ros_harness.planner_io import PlannerIO, trajectory_positions
from std_srvs.srv import Trigger

JOINTS = ["joint1", "joint2", "joint3"]
# stage workspaces at a fine lattice take seconds to build; the paper's 3R query is answered
# by its cheap searches, which need none of them
# (R_3R several seconds, R_1R and R_2R about half a second on a loaded 2-core machine)
FINE = dict(lattice_cell=0.008, fiber_samples=384, base_grid=1024, planning_timeout=20.0)


def stage_cells(markers_msg) -> set[str]:
    return {m.ns for m in markers_msg.markers if m.ns.endswith("_workspace")}


def test_a_caller_is_answered_before_the_markers_stage_workspaces_are_built(
        start_node, ros_install, probe, paper):
    start_node(installed_config(ros_install, "paper_3r.yaml"), **FINE)
    io = PlannerIO(probe, JOINTS)
    io.start = list(paper.query.start)
    client = probe.node.create_client(Trigger, "/fibration_planner/plan")
    assert client.wait_for_service(timeout_sec=30.0)
    # the start's stage workspaces begin building for the markers shortly after it arrives,
    # one lift per job; a call comes first, or after the current lift
    time.sleep(0.15)   # a joint state or two at 20 Hz
    mark = io.markers.mark()
    done = threading.Event()
    future = client.call_async(Trigger.Request())
    future.add_done_callback(lambda _: done.set())
    assert done.wait(60.0)
    answered = time.monotonic()
    assert future.result().success, future.result().message
    full = {f"stage_{m}_workspace" for m in range(1, 4)}
    shown = [stage_cells(m) for m in io.markers.messages[mark:]]
    assert not any(full <= cells for cells in shown), \
        "the markers' stage workspaces were complete before the caller was answered"
    io.markers.wait_for(lambda m: full <= stage_cells(m) and any(x.ns == "tip_path" for x in m.markers),
                        timeout=120.0, after=mark)
    assert time.monotonic() > answered


def planned(io: PlannerIO) -> np.ndarray:
    """The positions of the trajectory one successful ~/plan call publishes."""
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    return trajectory_positions(io.trajectories.wait_for(after=mark))


def test_two_identical_calls_with_the_same_seed_give_the_same_trajectory(start_node, ros_install,
                                                                        probe, paper):
    start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="seeded", seed=7)
    io = PlannerIO(probe, JOINTS, node="/seeded")
    io.set_start(paper.query.start)
    first, second = planned(io), planned(io)
    assert first.shape == second.shape and np.array_equal(first, second)


def test_two_node_processes_with_the_same_inputs_and_seed_publish_the_same_trajectory(
        start_node, ros_install, probe, paper5):
    """Across processes, where no answer is reused: the plan's work clock, not the wall, decides
    its schedule (the default 5R config, whose query needs the search)."""
    trajectories = []
    for name in ("first_process", "second_process"):
        start_node(installed_config(ros_install, "paper_5r.yaml"), node_name=name)
        io = PlannerIO(probe, [f"joint{i}" for i in range(1, 6)], node=f"/{name}")
        io.set_start(paper5.query.start)
        trajectories.append(planned(io))
    assert trajectories[0].shape == trajectories[1].shape
    assert np.array_equal(trajectories[0], trajectories[1])
