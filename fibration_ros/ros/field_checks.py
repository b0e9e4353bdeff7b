"""The refusal every input of the node can meet, and the field checks its inputs share.

Each check raises ``InputError`` with a one-line reason that the node logs, reports in its
diagnostics and returns to the caller. No node state lives here, nor in the modules that use
these checks for their messages (``start_and_goal``, ``obstacle_messages``), their
obstacles file (``obstacles_file``) or their parameters (``settings``).
"""
from __future__ import annotations

import math
from typing import Any

# a quaternion is a pure rotation about z when its x and y parts are within this of zero
# (after normalizing): about 2e-6 rad of tilt, far below any planar arm's mechanics
QUATERNION_TILT = 1e-6
QUATERNION_NORM = 1e-3   # |q| may be off 1 by this (float32 publishers), no more


class InputError(ValueError):
    """A message or parameter the node cannot use; the text says which field and why."""


def finite_number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_frame(frame_id: str, base_frame: str, what: str) -> None:
    """Inputs must be in the arm's base frame; an empty frame is taken to mean it."""
    if frame_id and frame_id != base_frame:
        raise InputError(f"{what} is in frame '{frame_id}' but the planner works in "
                         f"'{base_frame}' (no transforms are applied)")


def planar_yaw(q, what: str, why: str) -> float:
    """The yaw (rad, in [-pi, pi)) of an orientation ``q`` (x, y, z, w) that is a unit
    quaternion (within QUATERNION_NORM; all zeros, the messages' default, is not) turning about
    z only; anything else is refused (``why``: what the planar arm cannot take)."""
    qx, qy, qz, qw = (finite_number(v, f"{what} {name}") for v, name in ((q.x, "x"), (q.y, "y"), (q.z, "z"), (q.w, "w")))
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > QUATERNION_NORM:
        raise InputError(f"{what} is not a unit quaternion (|q| = {norm:.6g}); "
                         "a rotation about z by theta is (0, 0, sin(theta/2), cos(theta/2))")
    if math.hypot(qx, qy) / norm > QUATERNION_TILT:
        raise InputError(f"{what} ({qx:g}, {qy:g}, {qz:g}, {qw:g}) is not a pure rotation about z: {why}")
    theta = 2.0 * math.atan2(qz, qw)
    return (theta + math.pi) % (2 * math.pi) - math.pi
