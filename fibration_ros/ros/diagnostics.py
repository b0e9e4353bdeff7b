"""What the node shows about itself: the RViz markers of the latest picture and the
diagnostic_updater-style /diagnostics array."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from fibration_ros.ros.inputs import Snapshot
from fibration_ros.ros.markers import markers_msg
from fibration_ros.ros.outcome import Outcome, format_resolution, key_values, outcome_status
from fibration_ros.ros.start_and_goal import goal_kind


class MarkerPublisher:
    """~/markers, sent only when the picture changed. The stage workspaces' markers (thousands
    of triangles) are built once per set of workspaces and reused while it stays, so a new
    trajectory among the same stages costs only its own markers."""

    def __init__(self, publisher, clock):
        self._publisher, self._clock = publisher, clock
        self._key = None  # what the latest ~/markers showed
        self._cells: tuple | None = None  # (workspaces, frame, their markers)

    @property
    def watched(self) -> bool:
        """Does anyone subscribe to ~/markers (RViz, a recorder)? Pictures are made only then."""
        return self._publisher.get_subscription_count() > 0

    def publish(self, snapshot: Snapshot, workspaces, positions=None) -> None:
        settings = snapshot.settings
        # Repeated requests on unchanged inputs give the same picture: building and sending
        # the workspaces' triangles again would only cost time (latched anyway).
        key = (snapshot.scene, settings.resolution, settings.base_frame,
               settings.goal_tolerance, snapshot.start, goal_kind(snapshot.goal), snapshot.goal, len(workspaces),
               None if positions is None else positions.tobytes())
        if key == self._key:
            return
        self._key = key
        stamp = self._clock.now().to_msg()
        message = markers_msg(settings.base_frame, stamp, settings.arm,
                              settings.static_obstacles, snapshot.dynamic, snapshot.start,
                              snapshot.goal, settings.goal_tolerance, (), positions)
        if workspaces:
            if self._cells is None or self._cells[0] is not workspaces \
                    or self._cells[1] != settings.base_frame:
                cells = markers_msg(settings.base_frame, stamp, settings.arm, (), (), None, None,
                                    settings.goal_tolerance, workspaces).markers[1:]
                self._cells = (workspaces, settings.base_frame, cells)
            cells = self._cells[2]
            for marker in cells:
                marker.header.stamp = stamp
            # after the obstacles, before goal, arm and path: markers_msg's own order
            first = 1 + sum(1 for m in message.markers[1:] if m.ns.startswith("obstacles_"))
            message.markers = message.markers[:first] + list(cells) + message.markers[first:]
        self._publisher.publish(message)


def hardware_id(snapshot: Snapshot) -> str:
    return f"planar {snapshot.settings.arm.n}R arm in {snapshot.settings.base_frame}"


def diagnostics_array(node_name: str, stamp, snapshot: Snapshot, problems: list[str],
                      refused: dict, ignored: list[str], outcome: Outcome | None,
                      invalid: str, planner: str = "ready") -> DiagnosticArray:
    """diagnostic_updater style: one status per task (planning, inputs). ``planner``: the
    planning process's state (``preparing (...)`` until ~/plan is offered)."""
    if invalid:
        planning = DiagnosticStatus(level=DiagnosticStatus.WARN, message=invalid)
    elif planner.startswith("preparing"):
        planning = DiagnosticStatus(level=DiagnosticStatus.OK,
                                    message=f"planning process {planner}; ~/plan is offered when it is ready")
    elif outcome is None:
        planning = DiagnosticStatus(level=DiagnosticStatus.OK, message="idle, no plan yet")
    else:
        planning = outcome_status(outcome, "", "")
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
