"""The ``fibration_planner`` ROS 2 node: obstacles, joint state and a goal in; a verified
JointTrajectory or a diagnostic that says why there is none out.

This module only wires the parts together: ``node_parameters`` (declarations), ``node_inputs``
(the input state and its snapshots), ``node_scheduler`` (the worker thread in front of the
planning process), ``node_answers`` (planning and publishing the answers) and
``node_diagnostics`` (markers, /diagnostics).

Threads: input callbacks only validate and record; every planner call (stage workspaces,
planning, re-verification) is sent by one worker thread to the planning process
(``planning_process``), which the worker stops when a call overruns planning_timeout, so a long
computation never stalls the executor nor the next request. ``~/plan`` sits in its own
callback group and waits for the worker, while the MultiThreadedExecutor keeps serving the
topics on its other threads.
"""
from __future__ import annotations

import contextlib
import sys
from concurrent.futures import TimeoutError as FutureTimeout

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PolygonInstanceStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fibration_ros import node_parameters
from fibration_ros.conversions import (InputError, Settings, format_resolution, goal_from_point,
                                       ignored_joints, obstacle_from_polygon,
                                       settings_from_parameters, start_from_joint_state)
from fibration_ros.node_answers import KILL_GRACE_S, Answers
from fibration_ros.node_diagnostics import MarkerPublisher, diagnostics_array
from fibration_ros.node_inputs import InputState
from fibration_ros.node_parameters import StartupError
from fibration_ros.node_robot import DescriptionSubscription
from fibration_ros.node_scheduler import Scheduler
from fibration_ros.planning_process import PlanningProcess
from fibration_ros.result import Status

NODE_NAME = "fibration_planner"
# A burst of obstacle messages (one per obstacle) should cost one replan, not one each.
DEBOUNCE_S = 0.2
DIAGNOSTICS_PERIOD_S = 1.0
# ~/plan waits this much beyond planning_timeout: for jobs queued ahead of it (each bounded by
# planning_timeout + KILL_GRACE_S) and for a planning process restarted after a timeout.
SERVICE_WAIT_MARGIN_S = 30.0


class FibrationPlannerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        node_parameters.declare(self)
        try:
            settings = settings_from_parameters(node_parameters.current_values(self))
        except (InputError, ValueError) as error:
            super().destroy_node()
            raise StartupError(str(error)) from None

        self._state = InputState(settings)
        self._pending_validation: Settings | None = None
        self._core = PlanningProcess()  # used by the worker thread; closed at shutdown
        self._scheduler = Scheduler(self._core)

        self._inputs = MutuallyExclusiveCallbackGroup()
        self._service_group = MutuallyExclusiveCallbackGroup()
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        trajectory_pub = self.create_publisher(JointTrajectory, "~/trajectory", 10)
        infeasibility_pub = self.create_publisher(DiagnosticStatus, "~/infeasibility", latched)
        markers = MarkerPublisher(self.create_publisher(MarkerArray, "~/markers", latched),
                                  self.get_clock())
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._answers = Answers(self, self._state, self._core, trajectory_pub,
                                infeasibility_pub, markers)

        # Each message is one obstacle change, so none may be dropped: keep all, and a
        # flood pushes back on its (reliable) publisher instead of overwriting changes.
        obstacles_qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.TRANSIENT_LOCAL
                                   if settings.obstacles_durability == "transient_local"
                                   else DurabilityPolicy.VOLATILE)
        self.create_subscription(PolygonInstanceStamped, "~/obstacles", self._on_obstacle,
                                 obstacles_qos, callback_group=self._inputs)
        self.create_subscription(JointState, "joint_states", self._on_joint_state,
                                 qos_profile_sensor_data, callback_group=self._inputs)
        self.create_subscription(PointStamped, "~/goal", self._on_goal, 10,
                                 callback_group=self._inputs)
        DescriptionSubscription(self, self._reject, self._state.accept)
        self.create_service(Trigger, "~/plan", self._on_plan, callback_group=self._service_group)
        self.create_service(Trigger, "~/clear_obstacles", self._on_clear,
                            callback_group=self._inputs)
        self._debounce = self.create_timer(DEBOUNCE_S, self._on_settled,
                                           callback_group=self._inputs)
        self._debounce.cancel()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics,
                          callback_group=self._inputs)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        # Stage workspaces for the static scene start building right away.
        self._mark_changed("settings")
        self.get_logger().info(
            f"{settings.arm.n}R arm from {settings.robot.source}, "
            f"{len(settings.static_obstacles)} static obstacles, "
            f"goal {settings.goal}, {format_resolution(settings.resolution)}")

    # ------------------------------------------------------------------ parameters

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            self._pending_validation = settings_from_parameters(
                node_parameters.current_values(self, parameters))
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

    def _reject(self, source: str, problem: str) -> None:
        # a new complaint is logged at once; a stream repeating it, every few seconds
        # (rclpy fixes a call site's throttling on first use: one call site each)
        if self._state.reject(source, problem):
            self.get_logger().warning(problem)
        else:
            self.get_logger().warning(problem, throttle_duration_sec=5.0)

    def _mark_changed(self, what: str) -> None:
        self._state.mark_changed(what)
        self._debounce.reset()

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        try:
            key, obstacle = obstacle_from_polygon(msg, self._state.settings.base_frame)
        except InputError as error:
            self._reject("obstacles", f"ignored obstacle: {error}")
            return
        refusal = self._state.apply_obstacle(key, obstacle, msg.header.stamp)
        if refusal:
            self._reject("obstacles", refusal)
            return
        self._state.accept("obstacles")
        self._mark_changed("obstacles")

    def _on_goal(self, msg: PointStamped) -> None:
        try:
            goal = goal_from_point(msg, self._state.settings.base_frame)
        except InputError as error:
            self._reject("goal", f"ignored goal: {error}")
            return
        self._state.accept("goal")
        if self._state.set_goal(goal):
            self._mark_changed("goal")

    def _on_joint_state(self, msg: JointState) -> None:
        robot = self._state.settings.robot
        names = robot.arm.joint_names
        try:
            start = start_from_joint_state(msg, names)
        except InputError as error:
            self._reject("joint_states", f"ignored joint state: {error}")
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

    def _on_plan(self, request, response):
        snapshot = self._state.snapshot(to_plan=True)
        future = self._scheduler.submit(self._answers.plan, snapshot)
        wait = snapshot.settings.planning_timeout + KILL_GRACE_S + SERVICE_WAIT_MARGIN_S
        try:
            outcome = future.result(timeout=wait)
        except FutureTimeout:
            response.success = False
            response.message = (f"unknown: timeout: no answer within {wait:.0f} s; the result "
                                "will still be published when it comes")
            return response
        response.success = outcome.status is Status.FEASIBLE
        response.message = (f"{outcome.message} [obstacles revision "
                            f"{snapshot.obstacles_revision}, stamp {snapshot.obstacles_stamp}]")
        return response

    def _on_settled(self) -> None:
        self._debounce.cancel()
        changes, auto = self._state.take_changes()
        self._scheduler.submit(self._answers.refresh, changes,
                               self._state.snapshot(to_plan=auto))

    # ------------------------------------------------------------------ diagnostics

    def _publish_diagnostics(self) -> None:
        snapshot, problems, refused, ignored = self._state.report()
        self._diagnostics_pub.publish(diagnostics_array(
            self.get_name(), self.get_clock().now().to_msg(), snapshot, problems, refused,
            ignored, self._answers.last_outcome, self._answers.trajectory_invalid))

    def destroy_node(self):
        self._scheduler.close()
        return super().destroy_node()


def main(args=None) -> int:
    try:
        rclpy.init(args=args)
    except Exception as error:  # noqa: BLE001 - e.g. malformed --ros-args: one line, exit 2
        print(f"{NODE_NAME}: invalid arguments: {' '.join(str(error).split())}",
              file=sys.stderr)
        return 2
    try:
        node = FibrationPlannerNode()
    except (StartupError, ParameterException) as error:
        # bad start-up parameters: one line, no traceback, non-zero exit
        print(f"{NODE_NAME}: invalid parameters: {' '.join(str(error).split())}",
              file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # One SIGINT both shuts the context down (ExternalShutdownException) and raises
        # KeyboardInterrupt a moment later, which may land here.
        with contextlib.suppress(KeyboardInterrupt):
            executor.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
