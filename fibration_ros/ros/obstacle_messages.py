"""~/obstacles messages (geometry_msgs/PolygonInstanceStamped) -> the scene's obstacles.

The node bounds a message before it deserializes it (``polygon_size`` reads the point count
from the bytes), then validates it here; a refusal raises ``InputError`` naming the obstacle id
and why."""
from __future__ import annotations

import struct

import numpy as np

from fibration_ros.ros.field_checks import InputError, check_frame
from fibration_ros.core.scene import MAX_COORDINATE, Obstacle, SceneError, polygon_obstacle

# Default of the parameter max_polygon_points, which bounds what a client can make the node
# check.
MAX_POLYGON_POINTS = 4096


def obstacle_from_polygon(msg, base_frame: str, max_points: int = MAX_POLYGON_POINTS
                          ) -> tuple[int, Obstacle | None]:
    """geometry_msgs/PolygonInstanceStamped -> (id, obstacle), or (id, None) to remove it.

    The cheap checks run on all points at once (numpy) before the core's own validation, so a
    large bad polygon is refused in milliseconds; more than ``max_points`` points are refused,
    never simplified (a simplified outline could cut a corner off the obstacle)."""
    key = msg.polygon.id
    check_frame(msg.header.frame_id, base_frame, f"obstacle id {key}")
    points = msg.polygon.polygon.points
    if not points:
        return key, None
    if len(points) > max_points:
        raise InputError(too_many_points(key, len(points), max_points))
    xy = np.array([(p.x, p.y) for p in points], dtype=float)
    if not np.isfinite(xy).all():
        first = int(np.flatnonzero(~np.isfinite(xy).all(1))[0])
        raise InputError(f"obstacle 'id {key}' point {first} must be finite")
    if np.abs(xy).max() > MAX_COORDINATE:
        raise InputError(f"obstacle 'id {key}' has a coordinate beyond {MAX_COORDINATE:g}")
    try:
        return key, polygon_obstacle(xy.tolist(), name=f"id {key}")
    except SceneError as error:
        raise InputError(str(error)) from None


def too_many_points(key, count: int, max_points: int) -> str:
    return (f"obstacle id {key} has {count} points, more than max_polygon_points "
            f"({max_points}); it is refused, not simplified")


# CDR encapsulations (first two bytes of a serialized message) whose layout polygon_size
# reads: XCDR1 aligns 8-byte fields to 8, XCDR2 to 4.
_CDR = {b"\x00\x00": (">", 8), b"\x00\x01": ("<", 8), b"\x00\x06": (">", 4),
        b"\x00\x07": ("<", 4)}


def polygon_size(data: bytes) -> tuple[int | None, int] | None:
    """(id, point count) of a serialized PolygonInstanceStamped, read from its bytes without
    deserializing it, so an oversized polygon costs nothing; None if the layout is not known
    (the caller then bounds the message by its byte size)."""
    layout = _CDR.get(bytes(data[:2]))
    if layout is None or len(data) < 16:
        return None
    order, align8 = layout
    body = memoryview(data)[4:]

    def aligned(offset: int, size: int) -> int:
        return -(-offset // size) * size

    try:
        (frame_length,) = struct.unpack_from(order + "I", body, 8)  # after stamp sec, nanosec
        offset = aligned(12 + frame_length, 4)
        (count,) = struct.unpack_from(order + "I", body, offset)
        end = aligned(offset + 4 + 12 * count, align8)  # Point32 x, y, z; then int64 id
        key = struct.unpack_from(order + "q", body, end)[0] if end + 8 <= len(body) else None
    except struct.error:
        return None
    return key, count
