"""One planning answer as the node reports it (``Outcome``), and the messages it makes
(``outcome_messages``, the one place an outcome becomes messages): the ~/plan response, the
~/infeasibility status (also the planning entry of /diagnostics), the trajectory, the log line."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Iterable

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from trajectory_msgs.msg import JointTrajectory

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult, Reason, Status, Trajectory
from fibration_ros.ros.start_and_goal import goal_kind
from fibration_ros.ros.trajectory_message import trajectory_to_msg


def format_resolution(resolution: Resolution) -> str:
    return (f"base_grid={resolution.base_grid} lattice_cell={resolution.lattice_cell:g} "
            f"fiber_samples={resolution.fiber_samples} search_step={resolution.search_step:g}")


@dataclass(frozen=True)
class Outcome:
    """One planning answer as the node reports it, also for answers the planner never gave
    (such as 'no joint state yet'). ``message`` is one line starting with the status word, as
    the ~/plan contract says; ``trajectory`` is a new verified trajectory to publish (None for
    every other answer, a kept trajectory's included)."""

    status: Status
    reason: Reason | None
    message: str
    goal: tuple[float, ...] | None   # (x, y), a PoseGoal or a JointGoal
    resolution: Resolution
    stage: int | None = None
    evidence: dict[str, Any] = field(default_factory=dict)
    trajectory: Trajectory | None = field(default=None, compare=False)
    # the grid's cells a motion of the answer crosses, for the markers: [column0, row0, column1,
    # row1) rectangles of the unknown cells (grid_sweep.cells_report), or of the occupied ones
    # the start lies in; None: none
    marked_cells: tuple | None = field(default=None, compare=False)

    @classmethod
    def unknown(cls, reason: Reason, text: str, goal, resolution: Resolution,
                evidence: dict[str, Any] | None = None) -> "Outcome":
        return cls(Status.UNKNOWN, reason, f"unknown: {text}", goal, resolution,
                   evidence=evidence or {})

    @classmethod
    def of_result(cls, result: PlanResult, goal, resolution: Resolution) -> "Outcome":
        """The outcome of a planner's answer: its certificate's evidence, or what it tried; among
        an occupancy grid, which model of its unknown space the answer holds for, and the cells
        its motion crosses."""
        reason = result.reason
        message = " ".join(result.message.split()) or (reason.value if reason else "")
        if not message.startswith(result.status.value):
            message = f"{result.status.value}: {message}"
        grid_evidence, marked = unknown_space_evidence(result)
        if grid_evidence:
            held = grid_evidence["holds_for"]
            tag = f"holds for {held}" if held != "none" else (reason.value if reason else "holds for none")
            message += f" [unknown_space {grid_evidence['unknown_space']}, {tag}]"
        if result.certificate is not None:
            certificate = result.certificate.to_dict()
            evidence = {k: v for k, v in certificate.items() if k not in ("stage", "reason")}
            return cls(result.status, reason, message, goal, resolution, stage=result.certificate.stage,
                       evidence={**evidence, **grid_evidence}, marked_cells=marked)
        evidence = {"tried": result.tried} if result.tried else {}
        return cls(result.status, reason, message, goal, resolution, evidence={**evidence, **grid_evidence},
                   trajectory=result.trajectory, marked_cells=marked)

    @property
    def is_planning_status(self) -> bool:
        """Whether ~/infeasibility reports it: every answer but ``busy`` (no plan was made)."""
        return self.reason is not Reason.BUSY


def unknown_space_evidence(result: PlanResult) -> tuple[dict, tuple | None]:
    """(the values an answer among a grid adds to its status: the model asked for, which it holds
    for, the cells its motion crosses; the rectangles of those cells) from the planner's
    ``stats["unknown_space"]``; ({}, None) without a grid."""
    space = result.stats.get("unknown_space")
    if space is None:
        return {}, None
    evidence = {"unknown_space": space["model"], "holds_for": space["holds_for"] or "none"}
    cells = space.get("crossed") or space.get("start_cells")
    if cells is None:
        return evidence, None
    kind = "unknown_cells_crossed" if "crossed" in space else "occupied_cells_at_start"
    evidence[kind] = cells["cells"]
    evidence[f"{kind}_bounds"] = cells["bounds"] if cells["bounds"] is not None else "none"
    if space.get("crossed", {}).get("leaves_grid"):
        evidence["leaves_grid"] = True
    return evidence, tuple(map(tuple, cells["rectangles"]))


@dataclass(frozen=True)
class OutcomeMessages:
    """What one outcome says, message by message."""

    success: bool                        # ~/plan's success: a verified trajectory went out
    response: str                        # ~/plan's message
    status: DiagnosticStatus             # ~/infeasibility, and the planning entry of /diagnostics
    trajectory: JointTrajectory | None   # ~/trajectory
    log_level: str                       # "info" for feasible answers, "warning" for the others
    log: str


def outcome_messages(outcome: Outcome, snapshot, node_name: str) -> OutcomeMessages:
    """Every message of ``outcome``, for the inputs of ``snapshot`` (input_state.Snapshot):
    each says which inputs it is for (the start, the goal, the obstacle set)."""
    settings = snapshot.settings
    evidence = {**outcome.evidence, **snapshot.provenance()}
    trajectory = None if outcome.trajectory is None else trajectory_to_msg(
        outcome.trajectory, settings.base_frame, settings.robot.joint_offsets)
    response = (f"{outcome.message}{snapshot.goal_note()} [obstacles revision "
                f"{snapshot.obstacles_revision}, stamp {snapshot.obstacles_stamp}]")
    status = diagnostic_status(outcome, evidence, f"{node_name}: planning",
                               f"planar {settings.arm.n}R arm in {settings.base_frame}")
    return OutcomeMessages(outcome.status is Status.FEASIBLE, response, status, trajectory,
                           "info" if outcome.status is Status.FEASIBLE else "warning",
                           outcome.message)


def _text(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


def key_values(items: Iterable[tuple[str, Any]]) -> list[KeyValue]:
    return [KeyValue(key=str(k), value=_text(v)) for k, v in items]


def diagnostic_status(outcome: Outcome, evidence: dict, name: str, hardware_id: str) -> DiagnosticStatus:
    """The status of ``outcome`` with ``evidence`` as its values."""
    goal = list(outcome.goal) if outcome.goal is not None else "none"
    kind = goal_kind(outcome.goal) if outcome.goal is not None else "none"
    values = [("status", outcome.status.value), ("reason", outcome.reason.value if outcome.reason else "none"),
              ("stage", outcome.stage if outcome.stage is not None else "none"),
              ("goal", goal), ("goal_kind", kind), ("resolution", format_resolution(outcome.resolution))]
    values += sorted((k, v) for k, v in evidence.items() if k != "goal_kind")
    level = {Status.FEASIBLE: DiagnosticStatus.OK, Status.INFEASIBLE: DiagnosticStatus.ERROR,
             Status.UNKNOWN: DiagnosticStatus.WARN}[outcome.status]
    return DiagnosticStatus(level=level, name=name, message=outcome.message,
                            hardware_id=hardware_id, values=key_values(values))
