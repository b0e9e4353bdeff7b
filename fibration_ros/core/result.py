"""Typed planning outcomes: a verified trajectory, a certificate of infeasibility, or unknown.

Modelled on nav2's planner server: a failure carries a named reason, never a bare boolean.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import math

import numpy as np

from fibration_ros.core.blending import Polyline
from fibration_ros.core.scene import SceneError
from fibration_ros.core.time_parameterization import PublishedPoints, joint_limits, published_points, time_parameterize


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
    """Why an answer is what it is, for every answer this package gives: the planner's, the
    planning session's and the node's. The first group are proofs; the second are the planner's
    'unknown'; the third are the answers of a planning session and of the node that are not a
    run of the planner (no inputs yet, busy, its process failed, a kept or invalidated last
    trajectory). The values are the words the CLI, ~/plan and /diagnostics report."""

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
    START_IN_OCCUPIED_CELLS = "start_in_occupied_cells"  # the start's links lie in a grid's occupied cells
    # the session's and the node's answers that no run of the planner gave
    NO_JOINT_STATE = "no_joint_state"                  # no joint state has arrived
    NO_GOAL = "no_goal"                                # no goal has arrived or been set
    BUSY = "busy"                                      # the request was not taken up
    PLANNER_ERROR = "planner_error"                    # the planning process raised or ended
    TRAJECTORY_KEPT = "trajectory_kept"                # feasible: the last trajectory still holds
    TRAJECTORY_INVALIDATED = "trajectory_invalidated"  # an obstacle change blocks the trajectory

    @property
    def is_proof(self) -> bool:
        return self not in _NOT_PROOFS


_NOT_PROOFS = frozenset({Reason.SEARCH_EXHAUSTED, Reason.TIMEOUT, Reason.START_IN_NEAR_CONTACT,
                         Reason.DEPENDS_ON_UNKNOWN_SPACE, Reason.START_IN_OCCUPIED_CELLS, Reason.NO_JOINT_STATE,
                         Reason.NO_GOAL, Reason.BUSY, Reason.PLANNER_ERROR, Reason.TRAJECTORY_KEPT,
                         Reason.TRAJECTORY_INVALIDATED})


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
    """Joint positions (T x n), unwrapped, with times, velocities and accelerations: the points a
    joint_trajectory_controller interpolates (cubic with positions and velocities, quintic with
    accelerations too; between two points both give the same jerk-limited motion, up to the
    rounding of the values). ``path``: the verified path the motion follows, as its ends and
    corners (straight joint motions between them), when known; ``corners``: how many corners it
    has and how many the motion passes without stopping (``certified_blends.BlendReport``)."""

    joint_names: tuple[str, ...]
    positions: np.ndarray
    time_from_start: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray | None = None
    corners: dict[str, int] | None = None
    path: np.ndarray | None = None

    @classmethod
    def of_points(cls, joint_names, points: PublishedPoints, corners: dict[str, int] | None = None,
                  path: np.ndarray | None = None) -> "Trajectory":
        return cls(tuple(joint_names), points.positions, points.times, points.velocities, points.accelerations,
                   corners, path)

    @classmethod
    def timed(cls, joint_names, positions: np.ndarray, max_joint_velocity, max_joint_acceleration=None,
              max_joint_jerk=None) -> "Trajectory":
        """The motion along the path through ``positions`` that stops at every corner (with no
        scene to certify a blend against; the planner passes corners where it can:
        ``certified_blends``): jerk-limited, C2, time-optimal for its end states on each straight
        piece. No joint exceeds ``max_joint_velocity`` (rad/s), ``max_joint_acceleration``
        (rad/s^2; None: DEFAULT_MAX_JOINT_ACCELERATION = 2.0) or ``max_joint_jerk`` (rad/s^3;
        None: no jerk limit), each a scalar or one value per joint, at the points or between
        them; the motion stays on the path's segments; times increase strictly."""
        points = np.asarray(positions, dtype=float)
        if points.ndim != 2 or len(points) == 0 or not np.all(np.isfinite(points)):
            raise SceneError("positions must be a non-empty (T, n) array of finite joint values")
        limits = joint_limits(points.shape[1], max_joint_velocity, max_joint_acceleration, max_joint_jerk)
        polyline = Polyline.of(points)
        corners = {"corners": polyline.inner_corners, "blended": 0, "stopped": polyline.inner_corners}
        return cls.of_points(joint_names, published_points(time_parameterize(polyline, limits)), corners,
                             polyline.points[polyline.corners])

    def motion(self) -> tuple:
        """(times, positions, velocities, accelerations): what a controller interpolates, as
        ``verify_interpolated`` takes it."""
        return (self.time_from_start, self.positions, self.velocities, self.accelerations)

    def to_dict(self) -> dict[str, Any]:
        accelerations = None if self.accelerations is None else self.accelerations.tolist()
        return {"positions": self.positions.tolist(), "time_from_start": self.time_from_start.tolist(),
                "velocities": self.velocities.tolist(), "accelerations": accelerations,
                **({} if self.corners is None else {"corners": self.corners}),
                **({} if self.path is None else {"path": self.path.tolist()})}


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
