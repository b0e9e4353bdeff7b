"""One node's topics and services, as a client and a robot driver use them."""
from __future__ import annotations

from ros_harness.dds import Probe


def diagnostic_values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class PlannerIO:
    """Subscriptions and publishers for one node under test, with a joint state stream."""

    def __init__(self, probe: Probe, joint_names, node: str = "/fibration_planner",
                 markers: bool = True):
        """``markers``: subscribe to ~/markers (the node builds its pictures only for a
        subscriber)."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
        from geometry_msgs.msg import PointStamped, PolygonInstanceStamped
        from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                               ReliabilityPolicy, qos_profile_sensor_data)
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
        from visualization_msgs.msg import MarkerArray

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.probe = probe
        self.node = node
        self.joint_names = list(joint_names)
        self.trajectories = probe.subscribe(JointTrajectory, node + "/trajectory")
        # the node keeps one status for late joiners (its depth 1); this reader keeps ten, so a
        # warning followed within milliseconds by the replan's OK is not overwritten in its queue
        # before the executor takes it (a fast repair made that happen in test_node_autoreplan)
        statuses = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.infeasibility = probe.subscribe(DiagnosticStatus, node + "/infeasibility", statuses)
        self.diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics")
        self.markers = probe.subscribe(MarkerArray, node + "/markers", latched) if markers \
            else None
        self._goal = probe.publisher(PointStamped, node + "/goal")
        # as the node's subscription: every obstacle change arrives, a flood is slowed down
        self._obstacles = probe.publisher(PolygonInstanceStamped, node + "/obstacles",
                                          QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                                     reliability=ReliabilityPolicy.RELIABLE))
        self._joint_states = probe.node.create_publisher(JointState, "joint_states",
                                                         qos_profile_sensor_data)
        self.start = None
        self.extra_joints = {}
        # like a robot driver: the joint state streams whether or not anyone listens
        probe.node.create_timer(0.05, self.publish_joint_state)

    def publish_joint_state(self) -> None:
        """One joint state now (the stream sends one every 50 ms)."""
        from sensor_msgs.msg import JointState

        if self.start is None:
            return
        names = list(self.extra_joints) + self.joint_names[::-1]
        positions = list(self.extra_joints.values()) + list(self.start)[::-1]
        self._joint_states.publish(JointState(name=names, position=positions))

    def inputs(self, predicate, timeout: float = 10.0) -> dict[str, str]:
        """Wait until the node's /diagnostics 'inputs' entry satisfies predicate(values)."""
        name = self.node.rsplit("/", 1)[-1] + ": inputs"  # /diagnostics is shared

        def matches(array):
            return any(s.name == name and predicate(diagnostic_values(s)) for s in array.status)
        array = self.diagnostics.wait_for(matches, timeout, after=self.diagnostics.mark())
        return next(diagnostic_values(s) for s in array.status if s.name == name)

    def set_start(self, start) -> None:
        self.start = [float(v) for v in start]
        expected = str(self.start)
        self.inputs(lambda v: v["start"] == expected)

    def set_goal(self, x: float, y: float, frame: str = "base_link") -> None:
        from geometry_msgs.msg import PointStamped

        msg = PointStamped()
        msg.header.frame_id = frame
        msg.point.x, msg.point.y = float(x), float(y)
        self._goal.publish(msg)

    def obstacle(self, obstacle_id: int, points, frame: str = "base_link",
                 stamp_sec: int = 0) -> None:
        from geometry_msgs.msg import Point32, PolygonInstanceStamped

        msg = PolygonInstanceStamped()
        msg.header.frame_id = frame
        msg.header.stamp.sec = stamp_sec
        msg.polygon.id = obstacle_id
        msg.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in points]
        self._obstacles.publish(msg)

    def name(self, relative: str) -> str:
        return f"{self.node}/{relative}"

    def plan(self):
        from std_srvs.srv import Trigger

        return self.probe.call(Trigger, self.name("plan"))

    def plan_async(self):
        """Send ~/plan and return its future at once (the client lives as long as the io)."""
        from std_srvs.srv import Trigger

        if not hasattr(self, "_plan_client"):
            self._plan_client = self.probe.node.create_client(Trigger, self.name("plan"))
            assert self._plan_client.wait_for_service(timeout_sec=20.0)
        return self._plan_client.call_async(Trigger.Request())



def square(cx: float, cy: float, half: float):
    return [(cx - half, cy - half), (cx + half, cy - half), (cx + half, cy + half),
            (cx - half, cy + half)]


def trajectory_positions(msg):
    import numpy as np

    return np.array([list(p.positions) for p in msg.points])


def dynamic_rings(markers_msg) -> list:
    """The dynamic obstacle outlines a MarkerArray shows, as lists of (x, y)."""
    return [[(p.x, p.y) for p in m.points] for m in markers_msg.markers
            if m.ns == "obstacles_dynamic"]


def wait_dynamic(io: PlannerIO, predicate, timeout: float = 10.0):
    """Wait until the node's markers show dynamic obstacles satisfying predicate(rings)."""
    return io.markers.wait_for(lambda m: predicate(dynamic_rings(m)), timeout)


