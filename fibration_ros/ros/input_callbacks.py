"""The node's inputs as they arrive: ~/obstacles, ~/occupancy_grid, joint_states, ~/goal,
~/goal_pose, ~/goal_joints and ~/clear_obstacles. Each message is validated and recorded in the input state,
or refused (the reason logged, throttled by kind, and on /diagnostics), and a change is handed
to the worker once a burst of them pauses (a trailing debounce with a leading edge).

Nothing received is trusted: an obstacle's size is read from its bytes before it is
deserialized."""
from __future__ import annotations

import threading
import time

from geometry_msgs.msg import PointStamped, PolygonInstanceStamped, PoseStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.input_state import InputState
from fibration_ros.ros.obstacle_messages import obstacle_from_polygon, polygon_size, too_many_points
from fibration_ros.ros.occupancy_messages import grid_from_message
from fibration_ros.ros.refusal_log import RefusalLog
from fibration_ros.ros.robot import DescriptionSubscription
from fibration_ros.ros.start_and_goal import (JointGoal, goal_from_joint_state, goal_from_point, goal_from_pose,
                                               ignored_joints, start_from_joint_state)
from fibration_ros.ros.worker import Worker

# A change after this long a quiet spell is acted on at once; changes that follow it closer
# than this are coalesced, and acted on once they pause this long: a burst of obstacle messages
# (one per obstacle) costs the first change's work and one more, not one each.
DEBOUNCE_S = 0.2
# ~/occupancy_grid as map_server publishes /map and nav2's costmaps their grids: reliable and
# transient local, so a map latched before the node started arrives; depth 1, as only the newest
# grid counts (a stream's older grids still queued are dropped, never planned among).
OCCUPANCY_GRID_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
# An obstacle message whose point count cannot be read from its bytes (an unknown encoding)
# is deserialized only if no longer than its points plus this much (header, frame id).
OBSTACLE_OVERHEAD_BYTES = 4096


class InputCallbacks:
    """Subscriptions and ~/clear_obstacles in their callback groups: obstacles in one of their
    own (their validation is the costliest), occupancy grids in one of theirs (a large grid takes
    milliseconds to read), goals in one of their own (a goal is taken at once,
    so that a ~/plan call that follows it plans for it), joint states and the rest in a third.
    Timers run on the steady clock: they time the node's own work, also under use_sim_time."""

    def __init__(self, node, state: InputState, worker: Worker, steady_clock):
        self._node, self._state, self._worker = node, state, worker
        self._refusal_log = RefusalLog()
        self._change_lock = threading.Lock()
        self._last_change = -DEBOUNCE_S  # time.monotonic() of the latest input change
        self.group = MutuallyExclusiveCallbackGroup()
        obstacles, goals = MutuallyExclusiveCallbackGroup(), MutuallyExclusiveCallbackGroup()
        settings = state.settings
        # Each message is one obstacle change, so none may be dropped: keep all, and a flood
        # pushes back on its (reliable) publisher instead of overwriting changes.
        obstacles_qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.TRANSIENT_LOCAL
                                   if settings.obstacles_durability == "transient_local"
                                   else DurabilityPolicy.VOLATILE)
        # raw: the size is checked on the bytes, before deserializing creates a Python object per point
        node.create_subscription(PolygonInstanceStamped, "~/obstacles", self._on_obstacle_bytes,
                                 obstacles_qos, callback_group=obstacles, raw=True)
        node.create_subscription(OccupancyGrid, "~/occupancy_grid", self._on_grid, OCCUPANCY_GRID_QOS,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        # best effort and volatile: compatible with every publisher, so no QoS event handler
        # (one more entity every wake-up of the executor goes through, at the joint states' rate)
        node.create_subscription(JointState, "joint_states", self._on_joint_state, qos_profile_sensor_data,
                                 callback_group=self.group,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        # the newest accepted goal of any kind is the goal
        node.create_subscription(PointStamped, "~/goal", self._on_goal, 10, callback_group=goals)
        node.create_subscription(PoseStamped, "~/goal_pose", self._on_goal_pose, 10, callback_group=goals)
        node.create_subscription(JointState, "~/goal_joints", self._on_goal_joints, 10, callback_group=goals)
        DescriptionSubscription(node, self.reject, state.accept)
        node.create_service(Trigger, "~/clear_obstacles", self._on_clear, callback_group=self.group)
        self._debounce = node.create_timer(DEBOUNCE_S, self._on_settled, callback_group=self.group,
                                           clock=steady_clock, autostart=False)

    def reject(self, source: str, kind: str, problem: str) -> None:
        self._state.reject(source, problem)
        suffix = self._refusal_log.admit(f"{source}/{kind}")
        if suffix is not None:
            self._node.get_logger().warning(problem + suffix)

    def mark_changed(self, what: str) -> None:
        """Leading edge at once, the rest of a burst once it pauses (trailing debounce); the
        work under way for the inputs before stops."""
        self._state.mark_changed(what)
        self._worker.inputs_changed()
        now = time.monotonic()
        with self._change_lock:
            quiet = now - self._last_change >= DEBOUNCE_S
            self._last_change = now
            if not quiet:
                self._debounce.reset()
        if quiet:
            self._schedule_changes()

    def _on_settled(self) -> None:
        """The debounce timer: a burst has paused. Only the timer's own callback cancels it:
        cancelling it from another callback races the executor taking it, and rclpy then
        raises "timer is canceled" out of spin(), which ends the node."""
        self._debounce.cancel()
        self._schedule_changes()

    def _schedule_changes(self) -> None:
        """Hand the changes to the worker for the inputs as they are now (cheap: a snapshot and a
        queue entry; the worker does the rest)."""
        changes, auto = self._state.take_changes()
        if changes:   # else a leading edge took them already
            self._worker.refresh(changes, self._state.snapshot(to_plan=auto))

    def _on_obstacle_bytes(self, data: bytes) -> None:
        limit = self._state.settings.max_polygon_points
        size = polygon_size(data)
        if size is not None and size[1] > limit:
            self.reject("obstacles", "size", f"ignored obstacle: {too_many_points(size[0], size[1], limit)}")
            return
        if size is None and len(data) > 12 * limit + OBSTACLE_OVERHEAD_BYTES:
            self.reject("obstacles", "size", f"ignored obstacle: a message of {len(data)} "
                        f"bytes holds more than max_polygon_points ({limit}) points")
            return
        self._on_obstacle(deserialize_message(data, PolygonInstanceStamped))

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        settings = self._state.settings
        try:
            key, obstacle = obstacle_from_polygon(msg, settings.base_frame, settings.max_polygon_points)
        except InputError as error:
            self.reject("obstacles", "invalid", f"ignored obstacle: {error}")
            return
        refusal = self._state.apply_obstacle(key, obstacle, msg.header.stamp)
        if refusal:
            self.reject("obstacles", "full" if obstacle is not None else "unknown_id", refusal)
            return
        self._state.accept("obstacles")
        self.mark_changed("obstacles")

    def _on_grid(self, msg: OccupancyGrid) -> None:
        try:
            grid = grid_from_message(msg, self._state.settings.base_frame)
        except InputError as error:
            self.reject("occupancy_grid", "invalid", f"ignored occupancy grid: {error}; the previous one stays")
            return
        self._state.accept("occupancy_grid")
        if self._state.set_grid(grid, msg.header.stamp):
            self.mark_changed("obstacles")

    def _on_goal(self, msg: PointStamped) -> None:
        try:
            goal = goal_from_point(msg, self._state.settings.base_frame)
        except InputError as error:
            self.reject("goal", "invalid", f"ignored goal: {error}")
            return
        self._accept_goal(goal, "~/goal")

    def _on_goal_pose(self, msg: PoseStamped) -> None:
        try:
            goal = goal_from_pose(msg, self._state.settings.base_frame)
        except InputError as error:
            self.reject("goal", "invalid_pose", f"ignored goal_pose: {error}")
            return
        self._accept_goal(goal, "~/goal_pose")

    def _on_goal_joints(self, msg: JointState) -> None:
        robot = self._state.settings.robot
        try:
            # in the joint states' angles (a URDF's), planned in the planner's, as the start
            goal = JointGoal(robot.to_planner(goal_from_joint_state(msg, robot.arm.joint_names)))
        except InputError as error:
            self.reject("goal", "invalid_joints", f"ignored goal_joints: {error}")
            return
        self._accept_goal(goal, "~/goal_joints")

    def _accept_goal(self, goal, topic: str) -> None:
        self._state.accept("goal")
        if self._state.set_goal(goal, topic):
            self.mark_changed("goal")

    def _on_joint_state(self, msg: JointState) -> None:
        robot = self._state.settings.robot
        names = robot.arm.joint_names
        try:
            start = start_from_joint_state(msg, names)
        except InputError as error:
            self.reject("joint_states", "invalid", f"ignored joint state: {error}")
            return
        self._state.accept("joint_states")
        if self._state.set_start(robot.to_planner(start), ignored_joints(msg, names)):
            self.mark_changed("start")

    def _on_clear(self, request, response):
        removed, static = self._state.clear_obstacles()
        if removed:
            self.mark_changed("obstacles")
        response.success = True
        response.message = f"removed {removed} dynamic obstacles; {static} static obstacles from obstacles_file stay"
        return response
