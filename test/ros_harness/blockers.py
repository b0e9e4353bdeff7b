"""Obstacles the node tests drop on a planned path."""
from __future__ import annotations

import numpy as np
import shapely

from fibration_ros.core.kinematics import joint_positions, tip_path
from fibration_ros.core.result import Status
from fibration_ros.core.scene import Query, Scene, polygon_obstacle
from fibration_ros.planner import FibrationPlanner
from ros_harness.planner_io import square


def blocker_on(path_positions, scene: Scene, query: Query, half: float = 0.05):
    """A square on the planned tip path, clear of the arm at the start and of the goal, that
    still leaves a way round (asked of the core in-process: the test is about the node).
    Far from the base it only constrains the outer links, which keeps the detour easy."""
    tips = tip_path(scene.arm.link_lengths, path_positions)
    arm_at_start = shapely.LineString(joint_positions(scene.arm.link_lengths,
                                                      np.array(query.start)))
    for tip in tips[len(tips) // 10: 9 * len(tips) // 10: max(1, len(tips) // 20)]:
        box = square(float(tip[0]), float(tip[1]), half)
        shape = shapely.Polygon(box)
        if np.hypot(*tip) < 0.55 * scene.arm.total_length \
                or shape.distance(arm_at_start) < 0.1 \
                or shape.distance(shapely.Point(query.goal)) < 0.3:
            continue
        blocked = Scene(scene.arm, scene.obstacles + (polygon_obstacle(box),))
        # the node gets 20 s for the detour too; less made this helper flaky on a busy machine
        if FibrationPlanner(blocked).plan(query, time_budget=20.0).status is Status.FEASIBLE:
            return box
    raise AssertionError("no place for a blocking obstacle on the tip path")
