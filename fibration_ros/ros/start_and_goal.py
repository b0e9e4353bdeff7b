"""The query's two ends as the node receives them: the start from joint_states
(sensor_msgs/JointState), the goal from ~/goal (geometry_msgs/PointStamped) or the goal
parameter. A refusal raises ``InputError`` saying which field and why."""
from __future__ import annotations

import math
from typing import Any, Sequence

from fibration_ros.ros.input_checks import InputError, check_frame, finite_number
from fibration_ros.core.scene import MAX_COORDINATE


def check_goal(x: Any, y: Any, what: str) -> tuple[float, float]:
    point = (finite_number(x, f"{what} x"), finite_number(y, f"{what} y"))
    if max(abs(point[0]), abs(point[1])) > MAX_COORDINATE:
        raise InputError(f"{what} has a coordinate beyond {MAX_COORDINATE:g} m: {point}")
    return point


def goal_from_point(msg, base_frame: str) -> tuple[float, float]:
    """geometry_msgs/PointStamped -> planar goal (z is ignored: the arm is planar)."""
    check_frame(msg.header.frame_id, base_frame, "goal")
    return check_goal(msg.point.x, msg.point.y, "goal")


def start_from_joint_state(msg, joint_names: Sequence[str]) -> tuple[float, ...]:
    """sensor_msgs/JointState -> start configuration, matched by name (extra joints ignored).

    The message's own rule is that every array has one entry per name, or is empty: a message
    that breaks it pairs names and values in a way its sender did not mean, so it is refused
    whole, even when only velocity or effort is off."""
    if not msg.name:
        raise InputError("joint_states message is empty (no joint names)")
    if len(msg.position) != len(msg.name):
        raise InputError(f"joint_states has {len(msg.name)} names but "
                         f"{len(msg.position)} positions")
    for field_name in ("velocity", "effort"):
        values = getattr(msg, field_name)
        if len(values) and len(values) != len(msg.name):
            raise InputError(f"joint_states has {len(msg.name)} names but {len(values)} "
                             f"{field_name} entries")
    index: dict[str, int] = {}
    for i, name in enumerate(msg.name):
        if name in index:
            raise InputError(f"joint_states names joint '{name}' twice")
        index[name] = i
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise InputError(f"joint_states lacks joints {missing} (it has {list(msg.name)})")
    start = tuple(float(msg.position[index[name]]) for name in joint_names)
    if not all(math.isfinite(v) for v in start):
        raise InputError(f"joint_states has non-finite positions for {list(joint_names)}: "
                         f"{list(start)}")
    return start


def ignored_joints(msg, joint_names: Sequence[str]) -> list[str]:
    """Joints of an accepted joint state that the arm does not have (other robots' joints)."""
    ours = set(joint_names)
    return [name for name in msg.name if name not in ours]
