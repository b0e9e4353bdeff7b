"""Occupancy grids over real DDS (~/occupancy_grid, nav_msgs/OccupancyGrid): a map latched
before the node starts reaches it and is planned among two-sided (the trajectory checked against
the cell squares by the independent checker); a grid in another frame, and malformed ones (data
of the wrong length, a NaN or zero resolution, a tilted origin), are refused with the reason on
/diagnostics while the last good grid stays and is planned among; a streamed costmap's newest
grid replaces the one before, and a map whose only way runs through unknown cells answers
``depends_on_unknown_space`` on ~/plan and ~/infeasibility, and ~/markers shows the cells the
motion crosses; the markers show the grid's occupied and unknown cells within the arm's reach;
the unknown_space parameter turns that answer one-sided, and bad thresholds are refused."""
from __future__ import annotations

import json
import time

import numpy as np
import pytest
from oracles.independent_checker import check_trajectory
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from ros_harness.grids import blocked_squares, grid_frame, grid_message, grid_publisher
from ros_harness.planner_io import PlannerIO, diagnostic_values, trajectory_positions

from fibration_ros.core.grid_obstacles import within_reach
from fibration_ros.core.scenario_file import load_scenario
from repo_paths import SHARED

JOINTS = ["joint1", "joint2", "joint3"]
FEASIBLE = load_scenario(SHARED / "maps" / "occ_3r_022_feasible.yaml")
GATED = load_scenario(SHARED / "maps" / "occ_3r_020_unknown.yaml")


@pytest.fixture(scope="module")
def node(start_node, probe):
    """The node started after the feasible map was published, latched, with no subscriber yet."""
    publisher = grid_publisher(probe)
    data, resolution, origin = grid_frame(FEASIBLE)
    publisher.publish(grid_message(data, resolution, origin, stamp_sec=7))
    arm = FEASIBLE.scene.arm
    start_node(link_lengths=list(arm.link_lengths), link_radius=arm.link_radius, goal=list(FEASIBLE.query.goal),
               goal_tolerance=FEASIBLE.query.goal_tolerance, planning_timeout=10.0)
    return publisher


@pytest.fixture(scope="module")
def io(node, probe):
    io = PlannerIO(probe, JOINTS)
    io.set_start(FEASIBLE.query.start)
    return io


def _area(marker) -> float:
    """The area a TRIANGLE_LIST marker covers (its triangles are disjoint)."""
    xy = np.array([(p.x, p.y) for p in marker.points]).reshape(-1, 3, 2)
    (ax, ay), (bx, by) = (xy[:, 1] - xy[:, 0]).T, (xy[:, 2] - xy[:, 0]).T
    return float(np.abs(ax * by - ay * bx).sum() / 2)


def _markers(io, predicate, timeout: float = 20.0) -> dict:
    msg = io.markers.wait_for(lambda m: predicate({marker.ns: marker for marker in m.markers}), timeout)
    return {marker.ns: marker for marker in msg.markers}


def _set(io, **values):
    request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return io.probe.call(SetParameters, io.name("set_parameters"), request).results[0]


def test_a_map_latched_before_the_node_started_is_planned_among(io):
    inputs = io.inputs(lambda v: v["occupancy_grid"] != "none", timeout=20.0)
    assert inputs["occupancy_grid"].startswith("60 x 60 cells of 0.1 m") and inputs["obstacles_stamp"] == "7.000000000"
    mark = io.trajectories.mark()
    response = io.plan()
    assert response.success, response.message
    assert "[unknown_space two_sided, holds for any]" in response.message
    positions = trajectory_positions(io.trajectories.wait_for(after=mark))
    report = check_trajectory(blocked_squares(FEASIBLE), FEASIBLE.query, positions)
    assert report.ok, f"the trajectory meets an occupied or unknown cell: {report.detail}"
    status = io.infeasibility.wait_for(lambda s: diagnostic_values(s).get("holds_for") == "any")
    assert diagnostic_values(status)["unknown_space"] == "two_sided"
    # the markers: the occupied and the unknown cells within the arm's reach, exactly
    data, resolution, _ = grid_frame(FEASIBLE)
    arm = FEASIBLE.scene.arm
    near = within_reach(FEASIBLE.occupancy.grid, arm.total_length + arm.link_radius)
    shown = _markers(io, lambda m: "grid_occupied" in m and "grid_unknown" in m)
    for ns, mask in (("grid_occupied", data >= 65), ("grid_unknown", (data < 0) | ((data > 25) & (data < 65)))):
        assert np.isclose(_area(shown[ns]), (mask & near).sum() * resolution ** 2), ns
    assert "grid_crossed" not in shown


@pytest.mark.parametrize("change, reason", [
    ({"frame": "map"}, "occupancy grid is in frame 'map' but the planner works in 'base_link'"),
    ({"width": 61}, "data has 3600 values but width x height is 61 x 60"),
    ({"resolution": float("nan")}, "resolution must be finite, got nan"),
    ({"resolution": 0.0}, "resolution must be positive"),
    ({"tilt": True}, "is not a pure rotation about z"),
])
def test_a_refused_grid_says_why_and_the_last_good_one_stays(io, node, change, reason):
    before = io.inputs(lambda v: v["occupancy_grid"] != "none")
    data, resolution, origin = grid_frame(FEASIBLE)
    data = np.where(np.arange(data.size).reshape(data.shape) % 7 == 0, 100, data)   # cells everywhere
    msg = grid_message(data, change.get("resolution", resolution), origin, frame=change.get("frame", "base_link"),
                       width=change.get("width"), stamp_sec=99)
    if change.get("tilt"):
        msg.info.origin.orientation.x, msg.info.origin.orientation.w = 0.6, 0.8
    node.publish(msg)
    refused = io.inputs(lambda v: reason in v["problems"])
    assert "the previous one stays" in refused["problems"]
    assert (refused["obstacles_revision"], refused["occupancy_grid"]) == (before["obstacles_revision"],
                                                                          before["occupancy_grid"])
    response = io.plan()
    assert response.success and f"obstacles revision {before['obstacles_revision']}," in response.message, \
        response.message


def test_a_streamed_costmap_is_planned_among_its_newest_grid(io, node, probe):
    """Five grids at 5 Hz, the feasible map with a blob moving about, then the gated map: the
    answer is the gated map's (its only way runs through unknown cells)."""
    data, resolution, origin = grid_frame(FEASIBLE)
    for k in range(5):
        moving = data.copy()
        moving[2:6, 2 + 3 * k:6 + 3 * k] = 100   # a corner of the map, out of the arm's reach
        node.publish(grid_message(moving, resolution, origin, stamp_sec=100 + k))
        time.sleep(0.2)
    gated, resolution, origin = grid_frame(GATED)
    node.publish(grid_message(gated, resolution, origin, stamp_sec=200))
    io.inputs(lambda v: v["obstacles_stamp"] == "200.000000000")
    io.set_start(GATED.query.start)
    goal = GATED.query.goal
    assert _set(io, goal=list(goal), goal_tolerance=GATED.query.goal_tolerance).successful
    response = io.plan()
    assert response.message.startswith("unknown: depends on the unseen space") and not response.success
    assert "[unknown_space two_sided, depends_on_unknown_space]" in response.message
    status = io.infeasibility.wait_for(lambda s: diagnostic_values(s).get("reason") == "depends_on_unknown_space")
    values = diagnostic_values(status)
    assert int(values["unknown_cells_crossed"]) > 0 and values["holds_for"] == "none"
    assert values["obstacles_stamp"] == "200.000000000"
    # the region to look at: the crossed cells, within the bounds the answer names
    shown = _markers(io, lambda m: "grid_crossed" in m)
    crossed = shown["grid_crossed"]
    assert np.isclose(_area(crossed), int(values["unknown_cells_crossed"]) * resolution ** 2)
    x0, y0, x1, y1 = json.loads(values["unknown_cells_crossed_bounds"])
    xy = np.array([(p.x, p.y) for p in crossed.points])
    assert (xy >= (x0 - 1e-9, y0 - 1e-9)).all() and (xy <= (x1 + 1e-9, y1 + 1e-9)).all()


def test_the_unknown_space_parameter_and_bad_thresholds(io):
    """After the stream: the gated map, one-sided with its unknown cells occupied, is infeasible
    for that model only; thresholds that cross are refused and the last good ones stay."""
    assert _set(io, unknown_space="obstacle").successful
    response = io.plan()
    assert response.message.startswith("infeasible") and "[unknown_space obstacle, holds for obstacle]" \
        in response.message, response.message
    refused = _set(io, free_threshold=70)
    assert not refused.successful and "free_threshold < occupied_threshold" in refused.reason
    refused = _set(io, unknown_space="maybe")
    assert not refused.successful and "unknown_space must be one of two_sided, obstacle, free" in refused.reason
    assert _set(io, unknown_space="two_sided").successful
    assert "depends_on_unknown_space" in io.plan().message

