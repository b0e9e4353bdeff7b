"""The ``fibration_planner`` ROS 2 node: obstacles, joint state and a goal in; a verified
JointTrajectory or a diagnostic that says why there is none out.

This module only wires the parts together: ``parameters`` (declarations), ``inputs`` (the input
state and its snapshots), ``scheduler`` (the worker thread in front of the planning process),
``answers`` (planning and publishing the answers) and ``diagnostics`` (markers, /diagnostics);
``main`` starts and ends the process.

Threads: input callbacks only validate and record; every planner call (stage workspaces,
planning, re-verification) is sent by one worker thread to the planning process
(``planning_process``), which the worker stops when a call overruns its time, so a long
computation never stalls the executor nor the next request. Each ``~/plan`` call waits for
its answer on an executor thread of its own (a reentrant group; the executor has a thread for
each of MAX_CONCURRENT_CALLS callers plus the inputs'), and a caller beyond that is answered
``busy`` at once, so waiting callers can never starve the inputs.
Obstacles have a callback group of their own (their validation is the costliest), so they
never hold up joint states, goals, services or /diagnostics.

Nothing received is trusted: sizes are bounded before anything is read or deserialized,
files only as regular files of bounded size (package:// inside its package), and refusals
of obstacles_file read the same whether or not a file exists.
"""
from __future__ import annotations

import sys
import threading
import time
from concurrent.futures import CancelledError, TimeoutError as FutureTimeout

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PolygonInstanceStamped, PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fibration_ros.ros import parameters as node_parameters
from fibration_ros.ros.answers import KILL_GRACE_S, Answers
from fibration_ros.ros.diagnostics import MarkerPublisher, diagnostics_array
from fibration_ros.ros.input_checks import InputError
from fibration_ros.ros.inputs import InputState
from fibration_ros.ros.obstacle_messages import (obstacle_from_polygon, polygon_size,
                                                  too_many_points)
from fibration_ros.ros.obstacles_file import ObstaclesFileError
from fibration_ros.ros.outcome import NodeReason, Outcome, format_resolution
from fibration_ros.ros.parameters import StartupError
from fibration_ros.ros.refusal_log import RefusalLog
from fibration_ros.ros.robot import DescriptionSubscription
from fibration_ros.ros.scheduler import Scheduler, stage_key
from fibration_ros.ros.settings import Settings, settings_from_parameters
from fibration_ros.ros.start_and_goal import (JointGoal, goal_from_joint_state, goal_from_point, goal_from_pose,
                                               ignored_joints, start_from_joint_state)
from fibration_ros.ros.planning_process import PlanningProcess
from fibration_ros.core.result import Status

NODE_NAME = "fibration_planner"
# A change after this long a quiet spell is acted on at once; changes that follow it closer
# than this are coalesced, and acted on once they pause this long: a burst of obstacle messages
# (one per obstacle) costs the first change's work and one more, not one each.
DEBOUNCE_S = 0.2
DIAGNOSTICS_PERIOD_S = 1.0
# Requests DDS keeps for ~/plan before the node takes them (it takes them at once, as it
# never blocks on one): deep enough for any burst a client would send.
PLAN_QUEUE_DEPTH = 1000
# ~/plan callers waiting at once at most (each holds an executor thread); more are told busy.
MAX_CONCURRENT_CALLS = 64
# An obstacle message whose point count cannot be read from its bytes (an unknown encoding)
# is deserialized only if no longer than its points plus this much (header, frame id).
OBSTACLE_OVERHEAD_BYTES = 4096
# Answers that share one plan are sent this far apart: a client's response reader keeps only
# its last 10 samples by default, and every response of a service reaches every client of it
# (each keeps its own), so a burst of them all at once would overflow callers' queues.
RESPONSE_GAP_S = 0.01
# How often the node looks whether the planning process is ready, until it is.
READY_POLL_S = 0.05


class FibrationPlannerNode(Node):
    """The ``fibration_planner`` node. Every ~/plan call is answered (within planning_timeout
    and a grace period) with a message that starts with feasible, infeasible or unknown; a
    feasible answer's trajectory was verified against the obstacles and joint limits the answer
    names, and is published on ~/trajectory. Refused inputs are logged and reported on
    /diagnostics, never acted on. Startup with parameters that cannot work raises StartupError."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        settings = self._startup_settings()
        self._state = InputState(settings)
        self._pending_validation: Settings | None = None
        self._refusal_log = RefusalLog()
        self._response_lock = threading.Lock()
        self._last_response = 0.0
        self._calls_lock = threading.Lock()
        self._calls = 0  # ~/plan callers waiting now
        self._change_lock = threading.Lock()
        self._last_change = -DEBOUNCE_S  # time.monotonic() of the latest input change
        self._core = PlanningProcess()  # used by the worker thread; closed at shutdown
        self._create_outputs()
        self._create_inputs(settings)
        # the first picture for ~/markers: the static scene
        self._mark_changed("settings")
        self.get_logger().info(
            f"{settings.arm.n}R arm from {settings.robot.source}, "
            f"{len(settings.static_obstacles)} static obstacles, "
            f"goal {settings.goal}, {format_resolution(settings.resolution)}")

    def _startup_settings(self) -> Settings:
        """The parameters declared and read; refused (StartupError, the node destroyed) when
        they cannot work, with every misspelt override named on the same line."""
        node_parameters.declare(self)
        unmatched = node_parameters.unmatched(self._parameter_overrides)
        try:
            settings = settings_from_parameters(node_parameters.current_values(self))
        except (InputError, ValueError) as error:
            name = self.get_name()
            super().destroy_node()
            # a misspelt override is often why the others do not fit: say it on the same line
            raise StartupError("; ".join([str(error)] + unmatched), name) from None
        for sentence in unmatched:
            self.get_logger().warning(sentence)
        return settings

    def _create_outputs(self) -> None:
        """Publishers, and the parts that answer through them."""
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        trajectory_pub = self.create_publisher(JointTrajectory, "~/trajectory", 10)
        infeasibility_pub = self.create_publisher(DiagnosticStatus, "~/infeasibility", latched)
        # a new subscriber of ~/markers gets the latest picture, which nobody may have watched
        matched = PublisherEventCallbacks(matched=self._on_markers_matched)
        markers = MarkerPublisher(self.create_publisher(MarkerArray, "~/markers", latched,
                                                        event_callbacks=matched),
                                  self.get_clock())
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._answers = Answers(self, self._state, self._core, trajectory_pub,
                                infeasibility_pub, markers)
        self._scheduler = Scheduler(self._core, self._answers.plan, self._busy,
                                    self._answers.overdue)
        self._answers.schedule = self._scheduler

    def _create_inputs(self, settings: Settings) -> None:
        """Subscriptions, services, timers and parameter callbacks, in their callback groups."""
        self._inputs = MutuallyExclusiveCallbackGroup()
        self._obstacle_group = MutuallyExclusiveCallbackGroup()
        self._service_group = ReentrantCallbackGroup()
        # Each message is one obstacle change, so none may be dropped: keep all, and a
        # flood pushes back on its (reliable) publisher instead of overwriting changes.
        obstacles_qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.TRANSIENT_LOCAL
                                   if settings.obstacles_durability == "transient_local"
                                   else DurabilityPolicy.VOLATILE)
        # raw: the size is checked on the bytes, before deserializing creates a Python
        # object per point
        self.create_subscription(PolygonInstanceStamped, "~/obstacles", self._on_obstacle_bytes,
                                 obstacles_qos, callback_group=self._obstacle_group, raw=True)
        self.create_subscription(JointState, "joint_states", self._on_joint_state,
                                 qos_profile_sensor_data, callback_group=self._inputs)
        self.create_subscription(PointStamped, "~/goal", self._on_goal, 10,
                                 callback_group=self._inputs)
        # the newest accepted goal of any kind is the goal
        self.create_subscription(PoseStamped, "~/goal_pose", self._on_goal_pose, 10,
                                 callback_group=self._inputs)
        self.create_subscription(JointState, "~/goal_joints", self._on_goal_joints, 10,
                                 callback_group=self._inputs)
        DescriptionSubscription(self, self._reject, self._state.accept)
        self._start_planning_process()
        self.create_service(Trigger, "~/clear_obstacles", self._on_clear,
                            callback_group=self._inputs)
        self._debounce = self.create_timer(DEBOUNCE_S, self._on_settled,
                                           callback_group=self._inputs)
        self._debounce.cancel()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics,
                          callback_group=self._inputs)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

    # ------------------------------------------------------------------ parameters

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            self._pending_validation = settings_from_parameters(
                node_parameters.current_values(self, parameters))
        except ObstaclesFileError as error:
            # the reason a client sees never depends on which files exist; whoever runs the
            # node reads the full one on its console (stderr, which is not sent over DDS)
            print(f"{self.get_name()}: refused {error}", file=sys.stderr, flush=True)
            self.get_logger().warning(f"rejected parameters: {error.public}")
            return SetParametersResult(successful=False, reason=error.public)
        except (InputError, ValueError) as error:
            self.get_logger().warning(f"rejected parameters: {error}")
            self._state.reject("parameters", f"rejected parameters: {error}")
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        settings, self._pending_validation = self._pending_validation, None
        self._state.accept("parameters")
        goal_changed = any(p.name == "goal" for p in parameters)
        self._state.apply_settings(settings, goal_changed)
        self._mark_changed("goal" if goal_changed else "settings")

    # ------------------------------------------------------------------ inputs

    def _reject(self, source: str, kind: str, problem: str) -> None:
        self._state.reject(source, problem)
        suffix = self._refusal_log.admit(f"{source}/{kind}")
        if suffix is not None:
            self.get_logger().warning(problem + suffix)

    def _mark_changed(self, what: str) -> None:
        """Leading edge at once, the rest of a burst once it pauses (trailing debounce)."""
        self._state.mark_changed(what)
        now = time.monotonic()
        with self._change_lock:
            quiet = now - self._last_change >= DEBOUNCE_S
            self._last_change = now
            if not quiet:
                self._debounce.reset()
        if quiet:
            self._schedule_changes()

    def _on_obstacle_bytes(self, data: bytes) -> None:
        limit = self._state.settings.max_polygon_points
        size = polygon_size(data)
        if size is not None and size[1] > limit:
            self._reject("obstacles", "size", f"ignored obstacle: "
                         f"{too_many_points(size[0], size[1], limit)}")
            return
        if size is None and len(data) > 12 * limit + OBSTACLE_OVERHEAD_BYTES:
            self._reject("obstacles", "size", f"ignored obstacle: a message of {len(data)} "
                         f"bytes holds more than max_polygon_points ({limit}) points")
            return
        self._on_obstacle(deserialize_message(data, PolygonInstanceStamped))

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        settings = self._state.settings
        try:
            key, obstacle = obstacle_from_polygon(msg, settings.base_frame,
                                                  settings.max_polygon_points)
        except InputError as error:
            self._reject("obstacles", "invalid", f"ignored obstacle: {error}")
            return
        refusal = self._state.apply_obstacle(key, obstacle, msg.header.stamp)
        if refusal:
            self._reject("obstacles", "full" if obstacle is not None else "unknown_id",
                         refusal)
            return
        self._state.accept("obstacles")
        self._mark_changed("obstacles")

    def _on_goal(self, msg: PointStamped) -> None:
        try:
            goal = goal_from_point(msg, self._state.settings.base_frame)
        except InputError as error:
            self._reject("goal", "invalid", f"ignored goal: {error}")
            return
        self._accept_goal(goal)

    def _on_goal_pose(self, msg: PoseStamped) -> None:
        try:
            goal = goal_from_pose(msg, self._state.settings.base_frame)
        except InputError as error:
            self._reject("goal", "invalid_pose", f"ignored goal_pose: {error}")
            return
        self._accept_goal(goal)

    def _on_goal_joints(self, msg: JointState) -> None:
        robot = self._state.settings.robot
        try:
            # in the joint states' angles (a URDF's), planned in the planner's, as the start
            goal = JointGoal(robot.to_planner(goal_from_joint_state(msg, robot.arm.joint_names)))
        except InputError as error:
            self._reject("goal", "invalid_joints", f"ignored goal_joints: {error}")
            return
        self._accept_goal(goal)

    def _accept_goal(self, goal) -> None:
        self._state.accept("goal")
        if self._state.set_goal(goal):
            self._mark_changed("goal")

    def _on_joint_state(self, msg: JointState) -> None:
        robot = self._state.settings.robot
        names = robot.arm.joint_names
        try:
            start = start_from_joint_state(msg, names)
        except InputError as error:
            self._reject("joint_states", "invalid", f"ignored joint state: {error}")
            return
        self._state.accept("joint_states")
        if self._state.set_start(robot.to_planner(start), ignored_joints(msg, names)):
            self._mark_changed("start")

    def _on_clear(self, request, response):
        removed, static = self._state.clear_obstacles()
        if removed:
            self._mark_changed("obstacles")
        response.success = True
        response.message = (f"removed {removed} dynamic obstacles; {static} static obstacles "
                            "from obstacles_file stay")
        return response

    # ------------------------------------------------------------------ planning

    def _start_planning_process(self) -> None:
        """~/plan is offered once the planning process is ready (its kernels prepared), so a
        client's wait_for_service covers the first start's compilation and no plan pays for it."""
        self._plan_service = None
        self._core.start()
        self._preparing_since = time.monotonic()
        self.get_logger().info("preparing the planning process (loading the search kernels, or "
                               "compiling them on an install's first run); ~/plan is offered when "
                               "it is ready")
        self._offer_plan = self.create_timer(READY_POLL_S, self._offer_plan_when_ready,
                                             callback_group=self._inputs)

    def _offer_plan_when_ready(self) -> None:
        if self._core.preparing or self._plan_service is not None:
            return
        self._offer_plan.cancel()
        self._plan_service = self.create_service(
            Trigger, "~/plan", self._on_plan, callback_group=self._service_group,
            qos_profile=QoSProfile(depth=PLAN_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        took = time.monotonic() - self._preparing_since
        if self._core.preparation:
            self.get_logger().info(f"planning process ready after {took:.1f} s "
                                   f"({self._core.preparation}); offering ~/plan")
        else:   # it failed to start: ~/plan is offered all the same, and answers say why
            self.get_logger().error(f"the planning process did not become ready after {took:.1f} s; "
                                    "offering ~/plan, whose answers say what failed")

    def planner_state(self) -> str:
        """For /diagnostics: preparing (and for how long), or how the kernels were prepared."""
        if self._plan_service is None:
            return f"preparing ({time.monotonic() - self._preparing_since:.1f} s so far)"
        return f"ready ({self._core.preparation or 'failed to start'})"

    def _on_plan(self, request, response):
        snapshot = self._state.snapshot(to_plan=True)
        with self._calls_lock:
            admitted = self._calls < MAX_CONCURRENT_CALLS
            self._calls += admitted
        if not admitted:
            outcome = self._busy(snapshot, f"{MAX_CONCURRENT_CALLS} callers are already "
                                 "waiting; try again")
        else:
            try:
                # the scheduler answers within planning_timeout + grace (its clock stopped while
                # the planning process prepares); this only guards it
                outcome = self._await(self._scheduler.request_plan(snapshot),
                                      snapshot.settings.planning_timeout + KILL_GRACE_S + 5.0)
            except CancelledError:   # a caller sharing its plan gave up on it: nothing went out
                outcome = self._busy(snapshot, "no answer: a caller of the same plan gave up "
                                     "on it, so nothing was published for it; try again")
            except Exception as error:  # noqa: BLE001 - every caller gets an answer
                outcome = self._busy(snapshot, f"no answer ({error!r})")
            finally:
                with self._calls_lock:
                    self._calls -= 1
        response.success = outcome.status is Status.FEASIBLE
        response.message = (f"{outcome.message}{snapshot.goal_note()} [obstacles revision "
                            f"{snapshot.obstacles_revision}, stamp {snapshot.obstacles_stamp}]")
        with self._response_lock:
            time.sleep(max(0.0, self._last_response + RESPONSE_GAP_S - time.monotonic()))
            self._last_response = time.monotonic()
        return response

    def _await(self, future, seconds: float):
        """future.result(), waiting ``seconds`` plus whatever the planning process spends
        preparing meanwhile. Past that it gives up on the future (TimeoutError) only if it can
        still cancel it: once the worker claimed it, its answer is being published, and this
        waits for it, so the caller hears what went out."""
        began, prepared = time.monotonic(), self._core.preparation_clock()
        while True:
            left = began + seconds + self._core.preparation_clock() - prepared - time.monotonic()
            try:
                return future.result(timeout=max(0.0, min(left, 1.0)))
            except FutureTimeout:
                if left <= 1.0:
                    if future.cancel():
                        raise
                    return future.result()   # claimed: publishing, then set at once

    @staticmethod
    def _busy(snapshot, why: str) -> Outcome:
        return Outcome.unknown(NodeReason.BUSY, f"busy: {why}", snapshot.goal,
                               snapshot.settings.resolution)

    def _on_settled(self) -> None:
        """The debounce timer: a burst has paused. Only the timer's own callback cancels it:
        cancelling it from another callback races the executor taking it, and rclpy then
        raises "timer is canceled" out of spin(), which ends the node."""
        self._debounce.cancel()
        self._schedule_changes()

    def _schedule_changes(self) -> None:
        """Schedule the work for the inputs as they are now (cheap: a snapshot and a queue
        entry; the scheduler's worker does the rest)."""
        changes, auto = self._state.take_changes()
        if not changes:
            return  # a leading edge took them already
        snapshot = self._state.snapshot(to_plan=auto)
        # work that only builds stages may go on for a request that needs the same ones
        stages = None if auto else stage_key(snapshot)
        self._scheduler.background(
            lambda stop: self._answers.refresh(changes, snapshot, stop), stages)

    def _on_markers_matched(self, status) -> None:
        if status.current_count_change > 0:
            self._answers.resend()

    # ------------------------------------------------------------------ diagnostics

    def _publish_diagnostics(self) -> None:
        snapshot, problems, refused, ignored = self._state.report()
        self._diagnostics_pub.publish(diagnostics_array(
            self.get_name(), self.get_clock().now().to_msg(), snapshot, problems, refused,
            ignored, self._answers.last_outcome, self._answers.trajectory_invalid,
            self.planner_state()))

    def destroy_node(self):
        self._scheduler.close()
        return super().destroy_node()
