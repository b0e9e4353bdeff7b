"""Occupancy-grid updates with auto_replan over real DDS (a node, and a domain, of its own: its
joint states are its alone): occupied cells appearing clear of the trajectory keep it (said on
~/infeasibility, nothing published); unknown cells appearing ahead on it invalidate it, and the
new trajectory is clear of every occupied and unknown cell (the independent checker on the cell
squares)."""
from __future__ import annotations

import numpy as np
import pytest
from oracles.independent_checker import check_trajectory
from ros_harness.grids import blocked_squares, grid_frame, grid_message, grid_publisher
from ros_harness.planner_io import PlannerIO, diagnostic_values, trajectory_positions

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.scenario_file import load_scenario
from repo_paths import SHARED

JOINTS = ["joint1", "joint2", "joint3"]
FEASIBLE = load_scenario(SHARED / "maps" / "occ_3r_022_feasible.yaml")


def test_with_auto_replan_a_grid_update_keeps_or_replaces_the_trajectory(start_node, probe):
    arm, query = FEASIBLE.scene.arm, FEASIBLE.query
    start_node(node_name="grid_replanner", link_lengths=list(arm.link_lengths), link_radius=arm.link_radius,
               goal=list(query.goal), goal_tolerance=query.goal_tolerance, auto_replan=True, planning_timeout=10.0)
    publisher = grid_publisher(probe, "/grid_replanner")
    data, resolution, origin = grid_frame(FEASIBLE)
    publisher.publish(grid_message(data, resolution, origin, stamp_sec=1))
    io = PlannerIO(probe, JOINTS, node="/grid_replanner", markers=False)
    io.inputs(lambda v: v["occupancy_grid"] != "none")
    mark = io.trajectories.mark()
    io.start = list(query.start)
    positions = trajectory_positions(io.trajectories.wait_for(after=mark, timeout=30))
    # occupied cells clear of the trajectory (the first of a few places the checker finds clear)
    for row, column in ((10, 30), (45, 15), (30, 48), (50, 45)):
        away = data.copy()
        away[row:row + 4, column:column + 4] = 100
        if check_trajectory(blocked_squares(FEASIBLE, away), query, positions).ok:
            break
    else:
        pytest.fail("no place clear of the trajectory")
    marks = io.infeasibility.mark(), io.trajectories.mark()
    publisher.publish(grid_message(away, resolution, origin, stamp_sec=2))
    kept = io.infeasibility.wait_for(lambda s: diagnostic_values(s).get("trajectory") == "kept", after=marks[0])
    assert diagnostic_values(kept)["verified_for_revision"] == "2" and io.trajectories.mark() == marks[1]
    # unknown cells about the tip three quarters along
    tip = np.asarray(FEASIBLE.occupancy.grid.to_grid(joint_positions(arm.link_lengths,
                                                                     positions[3 * len(positions) // 4])[-1]))
    column, row = np.floor(tip).astype(int)
    ahead = away.copy()
    ahead[row - 1:row + 2, column - 1:column + 2] = -1
    marks = io.infeasibility.mark(), io.trajectories.mark()
    publisher.publish(grid_message(ahead, resolution, origin, stamp_sec=3))
    io.infeasibility.wait_for(lambda s: diagnostic_values(s).get("reason") == "trajectory_invalidated", after=marks[0])
    replaced = trajectory_positions(io.trajectories.wait_for(after=marks[1], timeout=30))
    report = check_trajectory(blocked_squares(FEASIBLE, ahead), query, replaced)
    assert report.ok, f"the new trajectory meets an occupied or unknown cell: {report.detail}"
