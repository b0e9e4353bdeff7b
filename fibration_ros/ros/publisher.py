"""Sending the node's answers: each outcome's trajectory, its ~/infeasibility status and its
log line (outcome.outcome_messages), and what /diagnostics says of the latest."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus

from fibration_ros.ros.outcome import Outcome, OutcomeMessages, outcome_messages


class OutcomePublisher:
    """Publishes outcomes in the order they come (one thread: the node's worker); ``status``
    and ``trajectory_invalid`` are read from others, for /diagnostics."""

    def __init__(self, node, trajectory_pub, infeasibility_pub):
        self._node = node
        self._trajectory_pub, self._infeasibility_pub = trajectory_pub, infeasibility_pub
        self.status: DiagnosticStatus | None = None   # the latest planning status sent
        self.trajectory_invalid = ""  # why the last trajectory no longer holds, if it does not

    def publish(self, outcome: Outcome, snapshot) -> OutcomeMessages:
        """Send ``outcome`` for the inputs of ``snapshot``: a new trajectory first, then (every
        answer but busy) the status, latched, so that a late subscriber reads the status now,
        never an old failure, and the log line."""
        messages = outcome_messages(outcome, snapshot, self._node.get_name())
        if messages.trajectory is not None:
            self._trajectory_pub.publish(messages.trajectory)
        if outcome.is_planning_status:
            self.status = messages.status
            self._infeasibility_pub.publish(messages.status)
            # rclpy fixes a log call site's severity on first use: one call per level
            if messages.log_level == "info":
                self._node.get_logger().info(messages.log)
            else:
                self._node.get_logger().warning(messages.log)
        return messages

    def invalidated(self, why: str) -> None:
        self.trajectory_invalid = why
