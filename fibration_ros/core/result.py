"""Typed planning outcomes: a verified trajectory, a certificate of infeasibility, or unknown.

Modelled on nav2's planner server: a failure carries a named reason, never a bare boolean.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import math

import numpy as np

from fibration_ros.core.timing import SAMPLE_PERIOD, time_parameterize


def plain(value: Any) -> Any:
    """JSON-safe copy: numpy scalars and arrays to Python, non-finite floats to strings."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


class Status(str, Enum):
    """The three answers: feasible (a verified trajectory), infeasible (a certificate), unknown
    (neither, within the budget)."""

    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    UNKNOWN = "unknown"


class Reason(str, Enum):
    """Why an answer is not feasible. The first group are proofs; the second are 'unknown'."""

    # proofs (certificates for the continuous problem)
    GOAL_BEYOND_REACH = "goal_beyond_reach"            # |goal| - tol > sum(l)
    GOAL_INSIDE_INNER_REACH = "goal_inside_inner_reach"  # |goal| + tol < 2 max(l) - sum(l)
    GOAL_IN_OBSTACLE = "goal_in_obstacle"              # tolerance disk inside a grown obstacle
    GOAL_REGION_DISCONNECTED = "goal_region_disconnected"  # free workspace splits base and goal
    START_IN_COLLISION = "start_in_collision"
    START_OUTSIDE_LIMITS = "start_outside_limits"      # a joint of the start lies outside its limits
    GOAL_OUT_OF_STAGE_REACH = "goal_out_of_stage_reach"  # stage m: goal farther than sum_{k>m} l_k
    # pose goals: the last link collides at every goal pose
    GOAL_LAST_LINK_BLOCKED = "goal_last_link_blocked"
    # joint goals: the tolerance box misses the limits / collides throughout / lies outside a
    # stage's start component
    GOAL_OUTSIDE_LIMITS = "goal_outside_limits"
    GOAL_IN_COLLISION = "goal_in_collision"
    GOAL_IN_OTHER_COMPONENT = "goal_in_other_component"
    # not decided
    SEARCH_EXHAUSTED = "search_exhausted"
    TIMEOUT = "timeout"
    START_IN_NEAR_CONTACT = "start_in_near_contact"    # within float rounding of an obstacle
    DEPENDS_ON_UNKNOWN_SPACE = "depends_on_unknown_space"  # a verified motion crosses unknown cells only

    @property
    def is_proof(self) -> bool:
        return self not in (Reason.SEARCH_EXHAUSTED, Reason.TIMEOUT, Reason.START_IN_NEAR_CONTACT,
                            Reason.DEPENDS_ON_UNKNOWN_SPACE)


@dataclass
class Certificate:
    """Proof of infeasibility: which stage (0 = before any stage) and rule, with evidence."""

    stage: int
    reason: Reason
    evidence: dict[str, Any] = field(default_factory=dict)
    explanation: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"stage": self.stage, "reason": self.reason.value,
                "explanation": self.explanation, **self.evidence}


@dataclass
class Trajectory:
    """Joint positions (T x n), unwrapped, with times, velocities and accelerations.

    The piecewise-linear path through ``positions`` is the verified one; ``timed`` makes it a
    motion a joint_trajectory_controller can follow within per-joint limits.
    """

    joint_names: tuple[str, ...]
    positions: np.ndarray
    time_from_start: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray | None = None

    @classmethod
    def timed(cls, joint_names, positions: np.ndarray, max_joint_velocity,
              max_joint_acceleration=None, sample_period: float = SAMPLE_PERIOD) -> "Trajectory":
        """Time-optimal timing along the path through ``positions`` (see ``timing``): no joint
        exceeds ``max_joint_velocity`` (rad/s) or ``max_joint_acceleration`` (rad/s^2; None:
        DEFAULT_MAX_JOINT_ACCELERATION = 2.0), each a scalar or one value per joint. At rest at
        the first and last point and at every corner; every given point is kept, and points are
        added at most ``sample_period`` apart on the same path; times increase strictly.
        """
        times, points, velocities, accelerations = time_parameterize(
            positions, max_joint_velocity, max_joint_acceleration, sample_period)
        return cls(tuple(joint_names), points, times, velocities, accelerations)

    def to_dict(self) -> dict[str, Any]:
        accelerations = None if self.accelerations is None else self.accelerations.tolist()
        return {"positions": self.positions.tolist(), "time_from_start": self.time_from_start.tolist(),
                "velocities": self.velocities.tolist(), "accelerations": accelerations}


@dataclass
class PlanResult:
    """One answer: ``trajectory`` exactly when feasible, ``certificate`` exactly when infeasible,
    ``unknown_reason`` and ``tried`` when unknown; ``message`` is one line starting with the
    status word."""

    status: Status
    joint_names: tuple[str, ...]
    trajectory: Trajectory | None = None
    certificate: Certificate | None = None
    unknown_reason: Reason | None = None
    message: str = ""          # one line for humans, e.g. the ROS service message
    tried: list[dict[str, Any]] = field(default_factory=list)  # resolutions attempted
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def reason(self) -> Reason | None:
        return self.certificate.reason if self.certificate else self.unknown_reason

    def to_json_dict(self) -> dict[str, Any]:
        return plain({
            "status": self.status.value,
            "joint_names": list(self.joint_names),
            "trajectory": self.trajectory.to_dict() if self.trajectory else None,
            "certificate": self.certificate.to_dict() if self.certificate else None,
            "unknown": ({"reason": self.unknown_reason.value, "tried": self.tried}
                        if self.status is Status.UNKNOWN and self.unknown_reason else None),
            "message": self.message,
            "stats": self.stats,
        })
