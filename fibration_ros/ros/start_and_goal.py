"""The query's two ends as the node receives them: the start from joint_states
(sensor_msgs/JointState), the goal from ~/goal (geometry_msgs/PointStamped, a tip point),
~/goal_pose (geometry_msgs/PoseStamped, a tip pose), ~/goal_joints (sensor_msgs/JointState, a
joint configuration) or the goal parameter (a point). A refusal raises ``InputError`` saying
which field and why.

A point goal is the plain pair (x, y), as before; a pose goal is a ``PoseGoal`` (x, y, theta)
and a joint goal a ``JointGoal`` (one angle per joint). Each compares equal only to a goal of
its own kind, so a change of kind is a change of goal (``goal_kind``, ``goal_query``)."""
from __future__ import annotations

import math
from typing import Any, Sequence

from fibration_ros.ros.field_checks import InputError, check_frame, finite_number, planar_yaw
from fibration_ros.core.scene import MAX_COORDINATE, MAX_JOINT_ANGLE, Query


class _KindOfGoal(tuple):
    """A goal of one kind (``kind``): equal only to a goal of its own kind, so a change of kind
    is a change of goal even where the numbers agree."""

    kind = ""

    def __eq__(self, other):
        return type(other) is type(self) and tuple.__eq__(self, other)

    def __ne__(self, other):
        return not self == other

    def __hash__(self):
        return hash((self.kind, tuple(self)))

    def __repr__(self):
        return f"{type(self).__name__}{tuple.__repr__(self)}"


class PoseGoal(_KindOfGoal):
    """A tip-pose goal (x, y, theta): the tip at (x, y) in base_frame, the last link's absolute
    angle theta (rad)."""

    kind = "pose"

    def __new__(cls, x: float, y: float, theta: float):
        return super().__new__(cls, (float(x), float(y), float(theta)))


class JointGoal(_KindOfGoal):
    """A joint-configuration goal: one angle (rad) per joint of the arm, in its joint order."""

    kind = "joints"

    def __new__(cls, positions):
        return super().__new__(cls, tuple(float(v) for v in positions))


def goal_kind(goal) -> str:
    """``point``, ``pose`` or ``joints`` (a plain pair is a point goal)."""
    return getattr(goal, "kind", "point")


def describe_goal(goal) -> str:
    """The goal in an answer's words: ``goal [x, y]``, ``pose goal [x, y, theta]``,
    ``joint goal [q1, ..]``."""
    values = "[" + ", ".join(f"{v:g}" for v in goal) + "]"
    return {"point": "goal ", "pose": "pose goal ", "joints": "joint goal "}[goal_kind(goal)] + values


def goal_query(start, goal, settings) -> Query:
    """The planning query for a goal of any kind, with the settings' tolerance of that kind."""
    kind = goal_kind(goal)
    if kind == "pose":
        return Query.pose(start, goal[0], goal[1], goal[2], settings.goal_tolerance,
                          settings.goal_orientation_tolerance)
    if kind == "joints":
        return Query.joints(start, tuple(goal), settings.goal_joint_tolerance)
    return Query(start, goal, settings.goal_tolerance)


def check_goal(x: Any, y: Any, what: str) -> tuple[float, float]:
    point = (finite_number(x, f"{what} x"), finite_number(y, f"{what} y"))
    if max(abs(point[0]), abs(point[1])) > MAX_COORDINATE:
        raise InputError(f"{what} has a coordinate beyond {MAX_COORDINATE:g} m: {point}")
    return point


def goal_from_point(msg, base_frame: str) -> tuple[float, float]:
    """geometry_msgs/PointStamped -> planar goal (z is ignored: the arm is planar)."""
    check_frame(msg.header.frame_id, base_frame, "goal")
    return check_goal(msg.point.x, msg.point.y, "goal")


def goal_from_pose(msg, base_frame: str) -> PoseGoal:
    """geometry_msgs/PoseStamped -> tip-pose goal: the position's x, y (z ignored, as for a
    point goal) and theta = the yaw of an orientation that is a pure rotation about z (the
    tool frame's x axis along the last link). A quaternion that tilts the frame out of the
    plane, or is not of unit length (within field_checks.QUATERNION_NORM; all zeros, the message's default,
    included), is refused with the reason: the planar arm cannot take it, and guessing a yaw
    from it would plan for a pose nobody asked for."""
    check_frame(msg.header.frame_id, base_frame, "goal_pose")
    x, y = check_goal(msg.pose.position.x, msg.pose.position.y, "goal_pose position")
    theta = planar_yaw(msg.pose.orientation, "goal_pose orientation",
                       "the arm is planar, its tool can only turn about the z axis")
    return PoseGoal(x, y, theta)


def goal_from_joint_state(msg, joint_names: Sequence[str]) -> JointGoal:
    """sensor_msgs/JointState -> joint goal, matched by name; every joint of the arm must be
    present (extra joints are ignored), velocities and efforts are not read."""
    goal = _positions_by_name(msg, joint_names, "goal_joints", check_arrays=False,
                              needed=f"; every arm joint is needed: {list(joint_names)}")
    if max(abs(v) for v in goal) > MAX_JOINT_ANGLE:
        raise InputError(f"goal_joints go beyond {MAX_JOINT_ANGLE:g} rad: {list(goal)}")
    return JointGoal(goal)


def start_from_joint_state(msg, joint_names: Sequence[str]) -> tuple[float, ...]:
    """sensor_msgs/JointState -> start configuration, matched by name (extra joints ignored).

    The message's own rule is that every array has one entry per name, or is empty: a message
    that breaks it pairs names and values in a way its sender did not mean, so it is refused
    whole, even when only velocity or effort is off."""
    return _positions_by_name(msg, joint_names, "joint_states", check_arrays=True)


def _positions_by_name(msg, joint_names: Sequence[str], what: str, check_arrays: bool,
                       needed: str = "") -> tuple[float, ...]:
    """The positions of ``joint_names`` in a JointState, refused (InputError naming ``what``)
    when it is empty, its positions (and with ``check_arrays`` its non-empty velocities and
    efforts) are not one per name, a name repeats, a joint is missing or a position is not
    finite."""
    if not msg.name:
        raise InputError(f"{what} message is empty (no joint names)")
    if len(msg.position) != len(msg.name):
        raise InputError(f"{what} has {len(msg.name)} names but {len(msg.position)} positions")
    for field_name in ("velocity", "effort") if check_arrays else ():
        values = getattr(msg, field_name)
        if len(values) and len(values) != len(msg.name):
            raise InputError(f"{what} has {len(msg.name)} names but {len(values)} "
                             f"{field_name} entries")
    index: dict[str, int] = {}
    for i, name in enumerate(msg.name):
        if name in index:
            raise InputError(f"{what} names joint '{name}' twice")
        index[name] = i
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise InputError(f"{what} lacks joints {missing} (it has {list(msg.name)}{needed})")
    positions = tuple(float(msg.position[index[name]]) for name in joint_names)
    if not all(math.isfinite(v) for v in positions):
        raise InputError(f"{what} has non-finite positions for {list(joint_names)}: "
                         f"{list(positions)}")
    return positions


def ignored_joints(msg, joint_names: Sequence[str]) -> list[str]:
    """Joints of an accepted joint state that the arm does not have (other robots' joints)."""
    ours = set(joint_names)
    return [name for name in msg.name if name not in ours]
