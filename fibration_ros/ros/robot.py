"""The arm the node plans for, with its joint limits, per-joint velocity and acceleration limits
and the offsets between ``joint_states`` angles and the planner's.

Two sources, one set of parameters:
- ``robot_description`` (URDF XML, the ROS convention) set: the chain from ``base_frame`` to
  ``tip_frame`` defines the arm (``urdf_arm.arm_from_urdf``); ``link_lengths``, ``joint_names``
  and ``joint_limits_*`` are still validated (so clearing ``robot_description`` always leaves
  a usable arm) but not used. The ``robot_description`` topic, as ``robot_state_publisher``
  publishes it, is written into that parameter (``DescriptionSubscription``), so a URDF from
  either goes through the same validation, the latest one wins, and ``ros2 param get`` shows
  the URDF in use.
- otherwise ``link_lengths``, ``joint_names``, ``joint_limits_lower`` / ``joint_limits_upper``.

A URDF that is not a planar chain raises ``SceneError`` naming the joint or link: at start-up
the node exits with that line; at run time the set is refused and the last good arm stays.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from fibration_ros.core.scene import Arm, SceneError
from fibration_ros.core.time_parameterization import DEFAULT_MAX_JOINT_ACCELERATION

DESCRIPTION_TOPIC = "robot_description"  # relative, as robot_state_publisher publishes it
# rad: the timing interpolates between verified points, and a point next to one at a limit may
# pass it by float rounding, far below what any controller checks
LIMIT_ROUNDING = 1e-9
# characters: a whole robot's expanded URDF is some hundred kB; anything far larger is refused
# before the parser spends seconds on it (the topic is open to any publisher)
MAX_DESCRIPTION_CHARS = 4 << 20


@dataclass(frozen=True)
class Robot:
    """The arm the node plans for, from link_lengths or a URDF, with its velocity and acceleration
    limits and the offsets between joint_states angles and the planner's."""

    arm: Arm                                # lengths, names and limits in planner angles
    velocity_limits: tuple[float, ...]      # rad/s per joint, finite
    max_joint_acceleration: float           # rad/s^2, every joint
    # planner angle = joint_states angle + offset (UrdfArm.to_planner); trajectories go out
    # with the offsets taken off (trajectory_message.trajectory_to_msg)
    joint_offsets: tuple[float, ...]
    source: str                             # where the arm comes from, for /diagnostics
    max_joint_jerk: tuple[float, ...] | None = None   # rad/s^3 per joint; None: no jerk limit

    def to_planner(self, q) -> tuple[float, ...]:
        """joint_states positions -> the planner's angles."""
        return tuple(float(v + offset) for v, offset in zip(q, self.joint_offsets))

    def outside_limits(self, positions: np.ndarray) -> list[str]:
        """The joints some trajectory point takes beyond its limits. A straight motion between
        points inside the limit box stays inside, so the points decide; a controller with
        position limits refuses such a trajectory, so the node never publishes one."""
        arm = self.arm
        beyond = (positions < arm.lower - LIMIT_ROUNDING) | (positions > arm.upper + LIMIT_ROUNDING)
        return [name for name, out in zip(arm.joint_names, beyond.any(axis=0)) if out]


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or not math.isfinite(value):
        raise SceneError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


def jerk_limits(value: Any, n: int) -> tuple[float, ...] | None:
    """``max_joint_jerk``: unset or empty -> None (no jerk limit); one number -> every joint's;
    one per joint as given."""
    # a parameter's double array arrives as array.array('d'), a file's list as a list
    sequence = hasattr(value, "__len__") and not isinstance(value, (str, bytes))
    if value is None or (sequence and not len(value)):
        return None
    values = list(value) if sequence else [value]
    if len(values) not in (1, n):
        raise SceneError(f"max_joint_jerk takes one value or one per joint ({n}), got {len(values)}")
    limits = tuple(_positive(v, "max_joint_jerk") for v in values)
    return limits * n if len(limits) == 1 else limits


def joint_limits(lower, upper, n: int) -> tuple:
    """``joint_limits_lower`` / ``_upper`` -> Arm.joint_limits; -inf/inf is a continuous joint,
    both unset or empty: every joint continuous."""
    lower, upper = list(lower or ()), list(upper or ())
    if not lower and not upper:
        return (None,) * n
    if len(lower) != n or len(upper) != n:
        raise SceneError(f"joint_limits_lower and joint_limits_upper need one entry per joint "
                         f"({n}), got {len(lower)} and {len(upper)}")
    limits = []
    for k, (low, high) in enumerate(zip(lower, upper)):
        if low == -math.inf and high == math.inf:
            limits.append(None)
        elif math.isinf(low) or math.isinf(high):
            raise SceneError(f"joint_limits[{k}] is [{low}, {high}]: a joint is limited on both "
                             "sides or continuous (-.inf and .inf)")
        elif not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise SceneError(f"joint_limits[{k}] is [{low}, {high}]: joint_limits_lower must be "
                             "below joint_limits_upper")
        else:
            limits.append((low, high))
    return tuple(limits)


def robot_from_parameters(values: Mapping[str, Any]) -> Robot:
    """The arm the parameter values define (None or missing = not set); SceneError saying
    which value is wrong."""
    velocity = _positive(values["max_joint_velocity"], "max_joint_velocity")
    acceleration = values.get("max_joint_acceleration")
    acceleration = DEFAULT_MAX_JOINT_ACCELERATION if acceleration is None else \
        _positive(acceleration, "max_joint_acceleration")
    lengths = tuple(values["link_lengths"] or ())
    arm = Arm(lengths, tuple(values["joint_names"] or ()), values["link_radius"],
              joint_limits(values.get("joint_limits_lower"), values.get("joint_limits_upper"),
                           len(lengths)))
    description = values.get("robot_description") or ""
    if not description.strip():
        return Robot(arm, (velocity,) * arm.n, acceleration, (0.0,) * arm.n,
                     f"parameters ({arm.n} joints)", jerk_limits(values.get("max_joint_jerk"), arm.n))
    if len(description) > MAX_DESCRIPTION_CHARS:
        raise SceneError(f"robot_description has {len(description)} characters, more than "
                         f"{MAX_DESCRIPTION_CHARS} (a URDF, not meshes)")
    from fibration_ros.core.urdf_arm import arm_from_urdf

    tip = (values.get("tip_frame") or "").strip() or None
    try:
        urdf = arm_from_urdf(description, str(values["base_frame"]).strip(), tip)
    except SceneError as error:
        raise SceneError(f"robot_description: {error}") from None
    # the URDF's links are lines; the node's link_radius thickens them as for any arm
    arm = Arm(urdf.arm.link_lengths, urdf.arm.joint_names, values["link_radius"],
              urdf.arm.joint_limits)
    return Robot(arm, tuple(float(v) for v in np.minimum(urdf.velocity_limits, velocity)),
                 acceleration, tuple(float(v) for v in urdf.joint_offsets),
                 f"robot_description ({urdf.base_frame} -> {urdf.tip_frame}: "
                 f"{', '.join(arm.joint_names)})", jerk_limits(values.get("max_joint_jerk"), arm.n))


class DescriptionSubscription:
    """The ``robot_description`` topic (reliable, transient local, as robot_state_publisher
    publishes it) -> the ``robot_description`` parameter. Its callback is in the node's default
    callback group, which the parameter services share, so a topic message and a parameter
    set are never validated at the same time."""

    def __init__(self, node, reject: Callable[[str, str], None], accept: Callable[[str], None]):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import String

        self._node, self._reject, self._accept = node, reject, accept
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(String, DESCRIPTION_TOPIC, self._on_description, latched)

    def _on_description(self, msg) -> None:
        from rclpy.parameter import Parameter

        if msg.data == self._node.get_parameter("robot_description").value:
            self._accept(DESCRIPTION_TOPIC)
            return  # robot_state_publisher republishes the same URDF: nothing to rebuild
        (result,) = self._node.set_parameters([Parameter("robot_description", value=msg.data)])
        if result.successful:
            self._accept(DESCRIPTION_TOPIC)
        else:
            topic = self._node.resolve_topic_name(DESCRIPTION_TOPIC)
            self._reject(DESCRIPTION_TOPIC, "invalid",
                         f"ignored {topic}: {result.reason}; the arm stays as it was")
