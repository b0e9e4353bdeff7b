"""~/markers over real DDS: the stage workspaces drawn as merged rectangles cover exactly the
planner's lattice cells, branch by branch; a subscriber that comes late gets the picture of
now, though nobody watched it being made; and a kept trajectory's picture is not drawn over by
the stage workspaces of the answer before it."""
from __future__ import annotations

import time

import numpy as np
from oracles.rectangles import covered
from ros_harness.node_process import JOINTS_5R, installed_config
from ros_harness.planner_io import PlannerIO, diagnostic_values, dynamic_rings, square, trajectory_positions
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_harness.blockers import blocker_on
from visualization_msgs.msg import MarkerArray

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query
from fibration_ros.planner import FibrationPlanner
from fibration_ros.ros.markers import BRANCH_COLORS

JOINTS = ["joint1", "joint2", "joint3"]
# paper_3r.yaml's resolution
RESOLUTION = Resolution(base_grid=256, lattice_cell=0.04, fiber_samples=64, search_step=0.05)


def branch_of(color) -> int:
    """The det J branch a colour stands for (ColorRGBA travels as float32)."""
    return next(b for b, c in BRANCH_COLORS.items() if np.allclose(
        (c.r, c.g, c.b, c.a), (color.r, color.g, color.b, color.a), atol=1e-6))


def test_the_stage_workspaces_markers_cover_the_planners_cells(start_node, ros_install,
                                                                probe):
    start_node(installed_config(ros_install, "paper_3r.yaml"))
    io = PlannerIO(probe, JOINTS)
    scenario = load_scenario(installed_config(ros_install, "paper_3r_scenario.yaml"))
    io.set_start(scenario.query.start)
    names = {f"stage_{m}_workspace" for m in range(1, 4)}
    markers = io.markers.wait_for(lambda msg: names <= {m.ns for m in msg.markers},
                                  timeout=60.0)
    stages = FibrationPlanner(scenario.scene, RESOLUTION).stage_workspaces(scenario.query.start)
    for workspace in stages:
        (marker,) = [m for m in markers.markers if m.ns == f"stage_{workspace.stage}_workspace"]
        assert len(marker.points) == len(marker.colors) and len(marker.points) % 6 == 0
        lattice = workspace.lattice
        corners = np.array([(p.x, p.y) for p in marker.points]).reshape(-1, 6, 2)
        # each rectangle's two triangles span its corners; back to lattice rows (x), cols (y)
        low = np.rint((corners.min(axis=1) + lattice.half_extent) / lattice.cell).astype(int)
        high = np.rint((corners.max(axis=1) + lattice.half_extent) / lattice.cell).astype(int)
        rectangles = np.stack([low[:, 0], high[:, 0], low[:, 1], high[:, 1]], axis=1)
        branches = np.array([branch_of(c) for c in marker.colors[::6]])
        up, down = workspace.elbow_up, workspace.elbow_down
        for branch, mask in ((0, up & down), (1, up & ~down), (-1, down & ~up)):
            drawn = covered(rectangles[branches == branch], mask.shape)
            assert np.array_equal(drawn, mask.astype(int)), (workspace.stage, branch)


def stage_names(msg) -> set[str]:
    return {m.ns for m in msg.markers if m.ns.endswith("_workspace")}


def test_a_late_subscriber_gets_the_picture_of_now(start_node, ros_install, probe):
    start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="unwatched")
    io = PlannerIO(probe, JOINTS, node="/unwatched", markers=False)
    scenario = load_scenario(installed_config(ros_install, "paper_3r_scenario.yaml"))
    io.set_start(scenario.query.start)
    box = square(2.0, 2.0, 0.1)
    io.obstacle(4, box)
    io.inputs(lambda v: v["dynamic_obstacles"] == "1")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    markers = probe.subscribe(MarkerArray, "/unwatched/markers", latched)
    msg = markers.wait_for(lambda m: stage_names(m), timeout=60.0)
    assert stage_names(msg) == {f"stage_{m}_workspace" for m in range(1, 4)}
    (ring,) = dynamic_rings(msg)
    assert np.allclose(ring[:-1], box) or np.allclose(ring[1:], box[::-1])
    arm = next(m for m in msg.markers if m.ns == "arm_start")
    assert np.isclose(arm.points[0].x, 0.0) and len(arm.points) == 4


def test_a_kept_trajectorys_picture_stays_over_the_answer_before_it(start_node, ros_install,
                                                                    probe, paper5):
    start_node(installed_config(ros_install, "paper_5r.yaml"), node_name="kept_picture",
               auto_replan=True, planning_timeout=20.0)
    io = PlannerIO(probe, JOINTS_5R, node="/kept_picture")
    mark = io.trajectories.mark()
    io.start = list(paper5.query.start)
    first = io.trajectories.wait_for(after=mark, timeout=60.0)
    query = Query(tuple(io.start), paper5.query.goal, paper5.query.goal_tolerance)
    box = blocker_on(trajectory_positions(first), paper5.scene, query)
    mark = io.trajectories.mark()
    io.obstacle(1, box)
    io.trajectories.wait_for(after=mark, timeout=60.0)
    # removed before the new trajectory's markers are due (they wait 0.3 s): its detour is
    # kept, and the markers show that, without the box and without stage workspaces
    status_mark, markers_mark = io.infeasibility.mark(), io.markers.mark()
    io.obstacle(1, [])
    io.infeasibility.wait_for(lambda s: diagnostic_values(s).get("trajectory") == "kept",
                              after=status_mark, timeout=30.0)
    kept = io.markers.wait_for(lambda m: not dynamic_rings(m) and not stage_names(m),
                               timeout=30.0, after=markers_mark)
    after = io.markers.messages.index(kept, markers_mark) + 1
    time.sleep(2.0)   # the replaced answer's markers (the box, its stages) would be out by now
    assert not [m for m in io.markers.messages[after:] if dynamic_rings(m) or stage_names(m)]
