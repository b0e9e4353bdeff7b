"""What the node reports about itself: the diagnostic_updater-style /diagnostics array."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from fibration_ros.ros.input_state import Snapshot
from fibration_ros.ros.occupancy_messages import grid_summary
from fibration_ros.ros.outcome import format_resolution, key_values
from fibration_ros.ros.start_and_goal import goal_kind


def hardware_id(snapshot: Snapshot) -> str:
    return f"planar {snapshot.settings.arm.n}R arm in {snapshot.settings.base_frame}"


def diagnostics_array(node_name: str, stamp, snapshot: Snapshot, problems: list[str],
                      refused: dict, ignored: list[str], status: DiagnosticStatus | None,
                      invalid: str, planner: str = "ready") -> DiagnosticArray:
    """diagnostic_updater style: one status per task (planning, inputs). ``status``: the
    latest planning status sent on ~/infeasibility; ``planner``: the planning process's state
    (``preparing (...)`` until ~/plan is offered)."""
    if invalid:
        planning = DiagnosticStatus(level=DiagnosticStatus.WARN, message=invalid)
    elif planner.startswith("preparing"):
        planning = DiagnosticStatus(level=DiagnosticStatus.OK,
                                    message=f"planning process {planner}; ~/plan is offered when it is ready")
    elif status is None:
        planning = DiagnosticStatus(level=DiagnosticStatus.OK, message="idle, no plan yet")
    else:
        planning = DiagnosticStatus(level=status.level, message=status.message, values=list(status.values))
    planning.name = f"{node_name}: planning"
    planning.hardware_id = hardware_id(snapshot)
    planning.values.extend(key_values([("planner", planner)]))

    missing = []
    if snapshot.start is None:
        missing.append("no joint state yet")
    if snapshot.goal is None:
        missing.append("no goal yet")
    inputs = DiagnosticStatus(
        level=DiagnosticStatus.WARN if missing or problems else DiagnosticStatus.OK,
        name=f"{node_name}: inputs", hardware_id=hardware_id(snapshot),
        message="; ".join(missing + problems) or "ok",
        values=key_values([
            ("start", list(snapshot.start) if snapshot.start else "none"),
            ("goal", list(snapshot.goal) if snapshot.goal else "none"),
            ("goal_kind", goal_kind(snapshot.goal) if snapshot.goal else "none"),
            ("static_obstacles", len(snapshot.settings.static_obstacles)),
            ("dynamic_obstacles", len(snapshot.dynamic)),
            ("occupancy_grid", grid_summary(snapshot.grid)),
            ("unknown_space", snapshot.settings.unknown_space.value),
            ("obstacles_revision", snapshot.obstacles_revision),
            ("obstacles_stamp", snapshot.obstacles_stamp),
            ("auto_replan", snapshot.settings.auto_replan),
            ("arm", snapshot.settings.robot.source),
            ("problems", "; ".join(problems) or "none"),
            ("ignored_joints", ignored or "none"),
            ("refused_messages", refused or "none"),
            ("resolution", format_resolution(snapshot.settings.resolution))]))
    array = DiagnosticArray(status=[planning, inputs])
    array.header.stamp = stamp
    return array
