"""~/occupancy_grid messages (nav_msgs/msg/OccupancyGrid) -> the core's ``OccupancyGrid``.

The grid must be in ``base_frame`` (nothing is transformed); its origin may turn it about z
(a yaw), never tilt it out of the arm's plane. Every other field is checked by the core
(``occupancy_grid``): a finite, positive resolution, width x height cells of data, values
-1..100. A refusal raises ``InputError`` naming the field."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.occupancy_grid import OccupancyGrid, occupancy_grid
from fibration_ros.core.scene import SceneError
from fibration_ros.ros.field_checks import InputError, check_frame, planar_yaw


def grid_from_message(msg, base_frame: str) -> OccupancyGrid:
    """nav_msgs/OccupancyGrid -> the validated grid; its origin's z is ignored (as a goal's)."""
    check_frame(msg.header.frame_id, base_frame, "occupancy grid")
    info = msg.info
    yaw = planar_yaw(info.origin.orientation, "occupancy grid origin orientation",
                     "the grid must lie in the arm's plane")
    # int8[] arrives as an array.array('b'): read in place, one copy into the grid
    data = np.frombuffer(msg.data, dtype=np.int8) if len(msg.data) else np.zeros(0, dtype=np.int8)
    try:
        return occupancy_grid(info.resolution, (info.origin.position.x, info.origin.position.y, yaw),
                              info.width, info.height, data)
    except SceneError as error:
        raise InputError(str(error)) from None


def grid_summary(grid: OccupancyGrid | None) -> str:
    """The grid in a few words, for /diagnostics."""
    if grid is None:
        return "none"
    return (f"{grid.width} x {grid.height} cells of {grid.resolution:g} m at "
            f"({grid.origin_x:g}, {grid.origin_y:g}, yaw {grid.origin_yaw:g})")
