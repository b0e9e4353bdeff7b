"""Occupancy grids as a map_server or a costmap publishes them: nav_msgs/OccupancyGrid messages
built from the cells, and a publisher with their QoS (reliable, transient local, depth 1)."""
from __future__ import annotations

import array
import math

import numpy as np


def latched_qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def grid_publisher(probe, node: str = "/fibration_planner"):
    """A latched publisher of ``node``'s ~/occupancy_grid, created at once (a map published
    before the node starts is what this is for: nobody subscribes yet)."""
    from nav_msgs.msg import OccupancyGrid

    return probe.node.create_publisher(OccupancyGrid, node + "/occupancy_grid", latched_qos())


def grid_message(data: np.ndarray, resolution: float, origin, frame: str = "base_link", stamp_sec: int = 0,
                 width: int | None = None, height: int | None = None):
    """The message of (height, width) cells ``data`` (row 0 at the origin), origin (x, y, yaw);
    ``width``/``height`` override the true ones (a malformed message)."""
    from nav_msgs.msg import OccupancyGrid

    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.header.stamp.sec = stamp_sec
    msg.info.resolution = float(resolution)
    msg.info.width = int(data.shape[1] if width is None else width)
    msg.info.height = int(data.shape[0] if height is None else height)
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin[0]), float(origin[1])
    msg.info.origin.orientation.z = math.sin(origin[2] / 2)
    msg.info.origin.orientation.w = math.cos(origin[2] / 2)
    msg.data = array.array("b", np.asarray(data, dtype=np.int8).tobytes())
    return msg


def grid_frame(scenario):
    """A scenario's grid as (cells, resolution, origin (x, y, yaw))."""
    grid = scenario.occupancy.grid
    return grid.data, grid.resolution, (grid.origin_x, grid.origin_y, grid.origin_yaw)


def blocked_squares(scenario, data=None):
    """The scenario's arm among the squares of every occupied and unknown cell of ``data``
    (default: its own grid's) at the default thresholds, for the independent checker."""
    from oracles.occupancy_maps import squares_scene

    cells, resolution, origin = grid_frame(scenario)
    data = cells if data is None else data
    return squares_scene(scenario.scene.arm, (data >= 65) | (data < 0) | ((data > 25) & (data < 65)), resolution,
                         origin)
