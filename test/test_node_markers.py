"""~/markers over real DDS: the stage workspaces drawn as merged rectangles cover exactly the
planner's lattice cells, branch by branch."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import PlannerIO, installed_config

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import load_scenario
from fibration_ros.planner import FibrationPlanner
from fibration_ros.ros.markers import BRANCH_COLORS
from fibration_ros.ros.planning_process import merged_rectangles

JOINTS = ["joint1", "joint2", "joint3"]
# paper_3r.yaml's resolution
RESOLUTION = Resolution(base_grid=256, lattice_cell=0.04, fiber_samples=64, search_step=0.05)


def covered(rectangles: np.ndarray, shape) -> np.ndarray:
    """How many of the rectangles (row_begin, row_end, col_begin, col_end) cover each cell."""
    count = np.zeros(shape, dtype=int)
    for r0, r1, c0, c1 in rectangles:
        count[r0:r1, c0:c1] += 1
    return count


@pytest.mark.parametrize("fill", [0.0, 0.3, 0.7, 1.0])
def test_merged_rectangles_cover_each_cell_of_the_mask_once(fill):
    rng = np.random.default_rng(int(fill * 10))
    mask = rng.random((37, 53)) < fill
    mask[5:20, 10:40] = fill > 0.5   # a block, as a stage's interior
    rectangles = merged_rectangles(mask)
    assert np.array_equal(covered(rectangles, mask.shape), mask.astype(int))
    assert len(rectangles) <= mask.sum()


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
