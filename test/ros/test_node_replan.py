"""Topic-driven replanning over real DDS, 5R default config with auto_replan: an
obstacle moved far from the path keeps the published trajectory (said on ~/infeasibility, no new
trajectory), one moved across it gives the warning and a detour, a flood coalesces, and memory
stays flat over 1000 obstacle updates (and 300 more through the planner's incremental update)."""
from __future__ import annotations

import time

import numpy as np
import pytest
from ros_harness.node_process import JOINTS_5R, installed_config, planning_process_pid, rss_kib
from ros_harness.planner_io import PlannerIO, diagnostic_values, dynamic_rings, square, trajectory_positions
from diagnostic_msgs.msg import DiagnosticStatus
from oracles.independent_checker import check_trajectory
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from ros_harness.blockers import blocker_on

from fibration_ros.core.scene import Query, Scene, polygon_obstacle

MOVING = 7  # the obstacle id moved about
# candidate places for a small square within the arm's reach; the test uses those the
# independent checker finds clear of the trajectory it got
CANDIDATES = [(2.6, 2.2), (2.4, 2.5), (-2.5, 2.3), (-2.3, 2.6), (2.8, -1.8), (3.0, -1.5)]
HALF = 0.08


@pytest.fixture(scope="module")
def node(start_node, ros_install):
    return start_node(installed_config(ros_install, "paper_5r.yaml"), auto_replan=True,
                      planning_timeout=20.0)


@pytest.fixture(scope="module")
def io(node, probe, paper5):
    io = PlannerIO(probe, JOINTS_5R)
    mark = io.trajectories.mark()
    io.start = list(paper5.query.start)
    io.trajectories.wait_for(after=mark, timeout=60)
    return io


def scene_with(paper5, *boxes) -> Scene:
    return Scene(paper5.scene.arm, paper5.scene.obstacles
                 + tuple(polygon_obstacle(b) for b in boxes))


# obstacle id -> the polygon the tests left there (the node's dynamic set)
PLACED: dict = {}


def far_places(io, paper5) -> list[tuple[float, float]]:
    positions = trajectory_positions(io.trajectories.messages[-1])
    clear = [p for p in CANDIDATES if check_trajectory(
        scene_with(paper5, square(*p, 2 * HALF)), paper5.query, positions).ok]
    assert len(clear) >= 2, "no two places clear of the trajectory"
    return clear[:2]


def revision(io) -> int:
    return int(io.inputs(lambda v: True)["obstacles_revision"])


def kept_for(io, after: int, rev: int, timeout: float = 30.0):
    return io.infeasibility.wait_for(
        lambda s: diagnostic_values(s).get("trajectory") == "kept"
        and diagnostic_values(s).get("verified_for_revision") == str(rev), timeout, after)


def test_far_obstacle_moves_keep_the_trajectory(io, paper5):
    places = far_places(io, paper5)
    traj_mark = io.trajectories.mark()
    for k in range(4):
        diag_mark = io.infeasibility.mark()
        io.obstacle(MOVING, square(*places[k % 2], HALF))
        rev = int(io.inputs(lambda v, k=k: v["dynamic_obstacles"] == "1"
                            and int(v["obstacles_revision"]) >= k + 1)["obstacles_revision"])
        status = kept_for(io, diag_mark, rev)
        values = diagnostic_values(status)
        assert status.level == DiagnosticStatus.OK, status.message
        assert values["status"] == "feasible" and values["obstacles_revision"] == str(rev)
        assert "kept" in status.message
        PLACED[MOVING] = square(*places[k % 2], HALF)
        time.sleep(0.6)  # the next move after a quiet spell, as a moving obstacle would
    time.sleep(1.0)  # a replan would have come by now
    assert io.trajectories.mark() == traj_mark, "a kept trajectory must not be republished"


def test_a_cutting_obstacle_warns_and_gives_a_detour(io, paper5):
    old = trajectory_positions(io.trajectories.messages[-1])
    query = Query(tuple(io.start), paper5.query.goal, paper5.query.goal_tolerance)
    box = blocker_on(old, scene_with(paper5, *PLACED.values()), query)
    traj_mark, diag_mark = io.trajectories.mark(), io.infeasibility.mark()
    io.obstacle(1, box)
    warning = io.infeasibility.wait_for(
        lambda s: s.level == DiagnosticStatus.WARN, timeout=30, after=diag_mark)
    assert diagnostic_values(warning)["reason"] == "trajectory_invalidated", warning.message
    assert "now collides" in warning.message
    new = io.trajectories.wait_for(after=traj_mark, timeout=30)
    # against the node's obstacle set now: the far square where it was left, and the box
    report = check_trajectory(scene_with(paper5, *PLACED.values(), box), query,
                              trajectory_positions(new))
    assert report.ok, report.detail
    PLACED[1] = box


def test_a_flood_coalesces_and_memory_stays_flat(io, paper5, node):
    """1000 updates of the far square, in bursts of 10 at flood rate, each burst's answer
    awaited: the planning process sees two obstacle sets per burst (its first change and its
    last), the node all 1000. A burst whose messages a loaded machine delivers with a pause
    longer than the debounce inside it is two bursts to the node (CI saw 6 of 100 once), so
    the count is asserted for nine bursts in ten, and far below one answer per update for all."""
    places = far_places(io, paper5)
    planner_pid = planning_process_pid(node.process.pid)
    before = rss_kib(node.process.pid), rss_kib(planner_pid)
    traj_mark = io.trajectories.mark()
    first = revision(io)
    per_burst = []
    for burst in range(100):
        mark = io.infeasibility.mark()
        for k in range(10):
            # shifted by at most 0.05 m: still inside the margin far_places checked
            io.obstacle(MOVING, square(places[k % 2][0] + 0.0005 * burst, places[k % 2][1],
                                       HALF))
            time.sleep(1 / 300)
        kept_for(io, mark, first + 10 * (burst + 1), timeout=60)
        per_burst.append(io.infeasibility.mark() - mark)
    after = rss_kib(node.process.pid), rss_kib(planner_pid)
    print(f"\n1000 obstacle updates: {sum(per_burst)} answers on ~/infeasibility (per burst: "
          f"{ {n: per_burst.count(n) for n in sorted(set(per_burst))} }); resident memory "
          f"node {before[0] / 1024:.1f} -> {after[0] / 1024:.1f} MiB, planning process "
          f"{before[1] / 1024:.1f} -> {after[1] / 1024:.1f} MiB")
    assert io.trajectories.mark() == traj_mark, "far moves must keep the trajectory"
    assert sorted(per_burst)[89] <= 2, "a burst should cost two answers at most, not one each"
    assert sum(per_burst) <= 300, "far more answers than bursts: updates are not coalesced"
    assert planning_process_pid(node.process.pid) == planner_pid, "the planner was restarted"
    assert after[0] - before[0] < 30 * 1024 and after[1] - before[1] < 30 * 1024


def test_the_planners_incremental_updates_keep_memory_flat(io, paper5, node):
    """Without auto_replan each settled obstacle set goes to the planner itself (its stage
    workspaces are rebuilt for ~/markers through update_obstacles): 300 more updates in bursts of
    10, each burst's markers awaited, the planning process's memory printed after a warm-up."""
    request = SetParameters.Request(
        parameters=[Parameter("auto_replan", value=False).to_parameter_msg()])
    (result,) = io.probe.call(SetParameters, io.name("set_parameters"), request).results
    assert result.successful, result.reason
    places = far_places(io, paper5)
    planner_pid = planning_process_pid(node.process.pid)
    before = None
    for burst in range(33):
        if burst == 3:  # warmed up: the stages and the planner's caches exist
            before = rss_kib(node.process.pid), rss_kib(planner_pid)
        for k in range(10):
            last = square(places[k % 2][0], places[k % 2][1] + 0.0005 * burst, HALF)
            io.obstacle(MOVING, last)
            time.sleep(1 / 300)
        io.markers.wait_for(lambda m, last=last: any(
            np.allclose(ring[:4], last) for ring in dynamic_rings(m)), timeout=60,
            after=max(0, io.markers.mark() - 1))
    after = rss_kib(node.process.pid), rss_kib(planner_pid)
    print(f"\n300 obstacle updates through the planner: resident memory node "
          f"{before[0] / 1024:.1f} -> {after[0] / 1024:.1f} MiB, planning process "
          f"{before[1] / 1024:.1f} -> {after[1] / 1024:.1f} MiB")
    assert planning_process_pid(node.process.pid) == planner_pid, "the planner was restarted"
    assert after[0] - before[0] < 30 * 1024 and after[1] - before[1] < 30 * 1024
