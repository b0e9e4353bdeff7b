"""One planning answer as the node reports it (``Outcome``), and its DiagnosticStatus: the
~/infeasibility message and the planning entry of /diagnostics."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Iterable

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Reason, Status
from fibration_ros.ros.start_and_goal import goal_kind


class NodeReason(str, Enum):
    """Why the node answered as it did where the planner's ``Reason`` does not say: an answer
    the planner never gave (no inputs yet, busy, its process failed) or the node's own check of
    the planner's trajectory. The values are the words ~/plan and /diagnostics report."""

    NO_JOINT_STATE = "no_joint_state"                  # no joint state has arrived
    NO_GOAL = "no_goal"                                # no goal has arrived or been set
    BUSY = "busy"                                      # the request was not taken up
    PLANNER_ERROR = "planner_error"                    # the planning process raised or ended
    VERIFICATION_FAILED = "verification_failed"        # the node's verification refused it
    OUTSIDE_JOINT_LIMITS = "outside_joint_limits"      # the trajectory leaves the joint limits
    TRAJECTORY_KEPT = "trajectory_kept"                # feasible: the last trajectory still holds
    TRAJECTORY_INVALIDATED = "trajectory_invalidated"  # an obstacle change blocks the trajectory

    def __str__(self) -> str:
        return self.value


def format_resolution(resolution: Resolution) -> str:
    return (f"base_grid={resolution.base_grid} lattice_cell={resolution.lattice_cell:g} "
            f"fiber_samples={resolution.fiber_samples} search_step={resolution.search_step:g}")


@dataclass(frozen=True)
class Outcome:
    """One planning answer as the node reports it, also for answers the planner never saw (such
    as 'no joint state yet'). ``message`` is one line starting with the status word, as the
    ~/plan contract says."""

    status: Status
    reason: Reason | NodeReason | None
    message: str
    goal: tuple[float, ...] | None   # (x, y), a PoseGoal or a JointGoal
    resolution: Resolution
    stage: int | None = None
    evidence: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def unknown(cls, reason: Reason | NodeReason, text: str, goal, resolution: Resolution,
                evidence: dict[str, Any] | None = None) -> "Outcome":
        return cls(Status.UNKNOWN, reason, f"unknown: {text}", goal, resolution,
                   evidence=evidence or {})

    @property
    def level(self) -> bytes:
        return {Status.FEASIBLE: DiagnosticStatus.OK, Status.INFEASIBLE: DiagnosticStatus.ERROR,
                Status.UNKNOWN: DiagnosticStatus.WARN}[self.status]


def outcome_from_result(result: PlanResult, goal, resolution: Resolution) -> Outcome:
    reason = result.reason
    message = " ".join(result.message.split()) or (reason.value if reason else "")
    if not message.startswith(result.status.value):
        message = f"{result.status.value}: {message}"
    if result.certificate is not None:
        certificate = result.certificate.to_dict()
        evidence = {k: v for k, v in certificate.items() if k not in ("stage", "reason")}
        return Outcome(result.status, reason, message, goal, resolution,
                       stage=result.certificate.stage, evidence=evidence)
    evidence = {"tried": result.tried} if result.tried else {}
    return Outcome(result.status, reason, message, goal, resolution, evidence=evidence)


def _text(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


def key_values(items: Iterable[tuple[str, Any]]) -> list[KeyValue]:
    return [KeyValue(key=str(k), value=_text(v)) for k, v in items]


def outcome_status(outcome: Outcome, name: str, hardware_id: str) -> DiagnosticStatus:
    """The ~/infeasibility message (and the planning entry of /diagnostics)."""
    goal = list(outcome.goal) if outcome.goal is not None else "none"
    kind = goal_kind(outcome.goal) if outcome.goal is not None else "none"
    values = [("status", outcome.status.value), ("reason", outcome.reason.value if outcome.reason else "none"),
              ("stage", outcome.stage if outcome.stage is not None else "none"),
              ("goal", goal), ("goal_kind", kind), ("resolution", format_resolution(outcome.resolution))]
    values += sorted((k, v) for k, v in outcome.evidence.items() if k != "goal_kind")
    return DiagnosticStatus(level=outcome.level, name=name, message=outcome.message,
                            hardware_id=hardware_id, values=key_values(values))
