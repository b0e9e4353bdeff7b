"""The ``fibration_planner`` ROS 2 node: obstacles, joint state and a goal in; a verified
JointTrajectory or a diagnostic that says why there is none out.

Threads: input callbacks only validate and record (under ``_lock``); every planner call (stage
workspaces, planning, re-verification) runs on one worker thread, so a long computation never
stalls the executor. ``~/plan`` sits in its own callback group and waits for the worker, while
the MultiThreadedExecutor keeps serving the topics on its other threads.
"""
from __future__ import annotations

import contextlib
import sys
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PolygonInstanceStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fibration_ros.conversions import (InputError, Outcome, Settings, format_resolution,
                                       goal_from_point, key_values, markers_msg,
                                       obstacle_from_polygon, outcome_from_result,
                                       outcome_status, settings_from_parameters,
                                       start_from_joint_state, trajectory_to_msg)
from fibration_ros.planner import FibrationPlanner
from fibration_ros.result import Status
from fibration_ros.scene import Obstacle, Query, Scene
from fibration_ros.verify import verify_trajectory

NODE_NAME = "fibration_planner"
# A burst of obstacle messages (one per obstacle) should cost one replan, not one each.
DEBOUNCE_S = 0.2
DIAGNOSTICS_PERIOD_S = 1.0
# How far (rad, any joint) the measured start may be from the planned path before the last
# plan no longer describes where the arm is.
START_DEVIATION_RAD = 0.05
# ~/plan waits this much beyond planning_timeout: jobs queued ahead of it and stage
# construction after an input change are not covered by the planner's own time budget.
SERVICE_WAIT_MARGIN_S = 30.0


@dataclass(frozen=True)
class _Spec:
    name: str
    default: object  # a value, or a Parameter.Type for parameters without a default
    description: str
    constraints: str = ""
    floating_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(description=self.description,
                                         additional_constraints=self.constraints,
                                         read_only=self.read_only)
        if self.floating_range:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=self.floating_range[0], to_value=self.floating_range[1], step=0.0)]
        if self.integer_range:
            descriptor.integer_range = [IntegerRange(
                from_value=self.integer_range[0], to_value=self.integer_range[1], step=1)]
        return descriptor


PARAMETERS = (
    _Spec("link_lengths", [1.0, 1.0, 0.8, 0.6, 0.4], "link lengths (m), base link first",
          "at least 2 entries, all > 0"),
    _Spec("joint_names", Parameter.Type.STRING_ARRAY,
          "joint names as in joint_states and the trajectory (default joint1..jointN)",
          "same length as link_lengths, distinct"),
    _Spec("link_radius", 0.0, "links are segments thickened by this radius (m)",
          floating_range=(0.0, 1.0)),
    _Spec("base_frame", "base_link", "frame of the obstacles, the goal and the markers",
          "non-empty"),
    _Spec("obstacles_file", "", "scenario-format YAML whose obstacles are static "
          "(a path or package://fibration_ros/...); empty for none"),
    _Spec("goal", Parameter.Type.DOUBLE_ARRAY, "end-effector goal [x, y] (m) until ~/goal "
          "sets another", "2 entries, or empty for none"),
    _Spec("goal_tolerance", 0.02, "the final tip must be within this of the goal (m)",
          floating_range=(0.001, 1.0)),
    _Spec("base_grid", 256, "cells per side of the base stage's grid",
          integer_range=(32, 2048)),
    _Spec("lattice_cell", 0.04, "workspace lattice cell size (m)",
          floating_range=(0.005, 0.5)),
    _Spec("fiber_samples", 64, "samples per fiber", integer_range=(16, 1024)),
    _Spec("search_step", 0.05, "search step (m)", floating_range=(0.005, 0.5)),
    _Spec("auto_replan", False, "replan when the goal or obstacles change, or when the arm "
          "leaves the last plan"),
    _Spec("max_joint_velocity", 1.0, "joint speed limit for timing the trajectory (rad/s)",
          floating_range=(0.01, 100.0)),
    _Spec("obstacles_durability", "volatile", "durability of the ~/obstacles subscription",
          "volatile or transient_local", read_only=True),
    _Spec("planning_timeout", 5.0, "time budget of one plan (s)",
          floating_range=(0.05, 600.0)),
)


class StartupError(Exception):
    """Start-up parameters that cannot work; main() prints it as one line."""


@dataclass(frozen=True)
class _Snapshot:
    """Everything one planner call needs, copied under the lock so it cannot change midway."""

    settings: Settings
    dynamic: tuple[Obstacle, ...]
    start: tuple[float, ...] | None
    goal: tuple[float, float] | None

    @property
    def scene(self) -> Scene:
        return Scene(self.settings.arm, self.settings.static_obstacles + self.dynamic)


@dataclass
class _LastPlan:
    scene: Scene
    positions: np.ndarray | None  # the published trajectory, None when there was none


def _densify(positions: np.ndarray, step: float = START_DEVIATION_RAD / 2) -> np.ndarray:
    out = [positions[:1]]
    for a, b in zip(positions[:-1], positions[1:]):
        count = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        out.append(a + np.linspace(0.0, 1.0, count + 1)[1:, None] * (b - a))
    return np.vstack(out)


def _deviation(dense: np.ndarray, q: tuple[float, ...]) -> float:
    """Max-joint distance from q to the nearest sample, with angles compared modulo 2 pi."""
    diff = np.asarray(q) - dense
    wrapped = (diff + np.pi) % (2 * np.pi) - np.pi
    return float(np.abs(wrapped).max(axis=1).min())


class FibrationPlannerNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        for spec in PARAMETERS:
            self.declare_parameter(spec.name, spec.default, spec.descriptor())
        try:
            settings = settings_from_parameters(self._parameter_values())
        except (InputError, ValueError) as error:
            super().destroy_node()
            raise StartupError(str(error)) from None

        self._lock = threading.Lock()
        self._settings = settings
        self._dynamic: dict[int, Obstacle] = {}
        self._start: tuple[float, ...] | None = None
        self._goal = settings.goal
        self._changes: set[str] = set()
        self._last: _LastPlan | None = None
        # where the arm was meant to be for the latest plan (its path, or its start while it
        # runs): joint states far from it mean the arm left the plan
        self._reference: np.ndarray | None = None
        self._last_outcome: Outcome | None = None
        self._input_problems: dict[str, str] = {}  # input -> why its latest message was refused
        self._trajectory_invalid = ""  # why the last trajectory no longer holds, if it does not
        self._pending_validation: Settings | None = None
        self._planner: FibrationPlanner | None = None  # worker thread only
        self._planner_key = None
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fibration_planning")

        self._inputs = MutuallyExclusiveCallbackGroup()
        self._service_group = MutuallyExclusiveCallbackGroup()
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._trajectory_pub = self.create_publisher(JointTrajectory, "~/trajectory", 10)
        self._infeasibility_pub = self.create_publisher(DiagnosticStatus, "~/infeasibility",
                                                        latched)
        self._markers_pub = self.create_publisher(MarkerArray, "~/markers", latched)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)

        obstacles_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.TRANSIENT_LOCAL
                                   if settings.obstacles_durability == "transient_local"
                                   else DurabilityPolicy.VOLATILE)
        self.create_subscription(PolygonInstanceStamped, "~/obstacles", self._on_obstacle,
                                 obstacles_qos, callback_group=self._inputs)
        self.create_subscription(JointState, "joint_states", self._on_joint_state,
                                 qos_profile_sensor_data, callback_group=self._inputs)
        self.create_subscription(PointStamped, "~/goal", self._on_goal, 10,
                                 callback_group=self._inputs)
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
            f"{settings.arm.n}R arm, {len(settings.static_obstacles)} static obstacles, "
            f"goal {self._goal}, {format_resolution(settings.resolution)}")

    # ------------------------------------------------------------------ parameters

    def _parameter_values(self, overrides=()) -> dict:
        values = {spec.name: self.get_parameter_or(spec.name, None) for spec in PARAMETERS}
        values = {name: (p.value if p is not None else None) for name, p in values.items()}
        values.update({p.name: p.value for p in overrides})
        return values

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        try:
            self._pending_validation = settings_from_parameters(self._parameter_values(parameters))
        except (InputError, ValueError) as error:
            self.get_logger().warning(f"rejected parameters: {error}")
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        settings, self._pending_validation = self._pending_validation, None
        goal_changed = any(p.name == "goal" for p in parameters)
        with self._lock:
            if settings.arm.joint_names != self._settings.arm.joint_names:
                self._start = None  # the old joint state does not describe the new joints
            self._settings = settings
            if goal_changed:
                self._goal = settings.goal
        self._mark_changed("goal" if goal_changed else "settings")

    # ------------------------------------------------------------------ inputs

    def _reject(self, source: str, problem: str) -> None:
        self._input_problems[source] = problem
        self.get_logger().warning(problem, throttle_duration_sec=5.0)

    def _accept(self, source: str) -> None:
        self._input_problems.pop(source, None)

    def _mark_changed(self, what: str) -> None:
        with self._lock:
            self._changes.add(what)
        self._debounce.reset()

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        try:
            key, obstacle = obstacle_from_polygon(msg, self._settings.base_frame)
        except InputError as error:
            self._reject("obstacles", f"ignored obstacle: {error}")
            return
        with self._lock:
            if obstacle is None:
                known = self._dynamic.pop(key, None) is not None
            else:
                self._dynamic[key] = obstacle
        if obstacle is None and not known:
            self._reject("obstacles", f"ignored removal of obstacle id {key}: no such id")
            return
        self._accept("obstacles")
        self._mark_changed("obstacles")

    def _on_goal(self, msg: PointStamped) -> None:
        try:
            goal = goal_from_point(msg, self._settings.base_frame)
        except InputError as error:
            self._reject("goal", f"ignored goal: {error}")
            return
        self._accept("goal")
        with self._lock:
            changed = goal != self._goal
            self._goal = goal
        if changed:
            self._mark_changed("goal")

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            start = start_from_joint_state(msg, self._settings.arm.joint_names)
        except InputError as error:
            self._reject("joint_states", f"ignored joint state: {error}")
            return
        self._accept("joint_states")
        with self._lock:
            first = self._start is None
            self._start = start
            # Only auto_replan cares where the arm went; flag once per plan, not per message.
            reference = self._reference
            moved = (self._settings.auto_replan and reference is not None
                     and "start" not in self._changes
                     and _deviation(reference, start) > START_DEVIATION_RAD)
        if first or moved:
            self._mark_changed("start")

    def _on_clear(self, request, response):
        with self._lock:
            removed = len(self._dynamic)
            self._dynamic.clear()
            static = len(self._settings.static_obstacles)
        if removed:
            self._mark_changed("obstacles")
        response.success = True
        response.message = (f"removed {removed} dynamic obstacles; {static} static obstacles "
                            "from obstacles_file stay")
        return response

    def _snapshot_locked(self) -> _Snapshot:
        return _Snapshot(self._settings, tuple(self._dynamic[k] for k in sorted(self._dynamic)),
                         self._start, self._goal)

    def _snapshot(self) -> _Snapshot:
        with self._lock:
            return self._snapshot_locked()

    # ------------------------------------------------------------------ planning

    def _on_plan(self, request, response):
        snapshot = self._snapshot()
        future: Future = self._worker.submit(self._plan_job, snapshot)
        wait = snapshot.settings.planning_timeout + SERVICE_WAIT_MARGIN_S
        try:
            outcome = future.result(timeout=wait)
        except FutureTimeout:
            response.success = False
            response.message = (f"unknown: timeout: no answer within {wait:.0f} s; the result "
                                "will still be published when it comes")
            return response
        response.success = outcome.status is Status.FEASIBLE
        response.message = outcome.message
        return response

    def _on_settled(self) -> None:
        self._debounce.cancel()
        with self._lock:
            changes, self._changes = self._changes, set()
        self._worker.submit(self._refresh_job, changes)

    def _planner_for(self, snapshot: _Snapshot) -> FibrationPlanner:
        """One planner per scene and resolution: it keeps its stages for as long as they hold."""
        key = (snapshot.scene, snapshot.settings.resolution)
        if key != self._planner_key:
            self._planner = FibrationPlanner(snapshot.scene, snapshot.settings.resolution)
            self._planner_key = key
        return self._planner

    def _refresh_job(self, changes: set[str]) -> None:
        """After inputs settle: re-check the last trajectory, then replan or just prepare."""
        snapshot = self._snapshot()
        try:
            last = self._last
            if last is not None and last.positions is not None and snapshot.scene != last.scene \
                    and len(last.positions[0]) == snapshot.settings.arm.n:
                verdict = verify_trajectory(snapshot.scene, last.positions)
                if not verdict.ok:
                    self._invalidated(snapshot, verdict)
            ready = snapshot.start is not None and snapshot.goal is not None
            if snapshot.settings.auto_replan and ready:
                self._plan_job(snapshot)
            elif snapshot.start is not None:
                self._publish_markers(snapshot, self._planner_for(snapshot)
                                      .stage_workspaces(snapshot.start))
            else:
                self._publish_markers(snapshot, ())
        except Exception as error:  # noqa: BLE001 - the node must outlive a core failure
            if not self.context.ok():
                return  # shut down mid-computation: nobody is left to tell
            self.get_logger().error(f"updating after {sorted(changes)} failed: {error!r}")

    def _invalidated(self, snapshot: _Snapshot, verdict) -> None:
        segment = verdict.failed_segment
        self._trajectory_invalid = (f"the last trajectory now collides (segment {segment}, "
                                    f"clearance {verdict.min_clearance:.4f} m)")
        outcome = Outcome.unknown("trajectory_invalidated",
                                  self._trajectory_invalid + " after an obstacle update",
                                  snapshot.goal, snapshot.settings.resolution,
                                  {"failed_segment": segment,
                                   "min_clearance": verdict.min_clearance})
        self._report(outcome, snapshot)

    def _plan_job(self, snapshot: _Snapshot) -> Outcome:
        try:
            outcome = self._plan(snapshot)
        except Exception as error:  # noqa: BLE001 - a core failure is an answer, not a crash
            if not self.context.ok():
                raise  # shut down mid-plan: its publications failed, nobody is left to tell
            self.get_logger().error(f"planner failed: {error!r}")
            outcome = Outcome.unknown("planner_error", f"the planner raised {error!r}",
                                      snapshot.goal, snapshot.settings.resolution)
        self._report(outcome, snapshot)
        return outcome

    def _plan(self, snapshot: _Snapshot) -> Outcome:
        settings = snapshot.settings
        resolution = settings.resolution
        if snapshot.start is None:
            names = ", ".join(settings.arm.joint_names)
            return Outcome.unknown("no_joint_state", "no joint state has arrived yet on "
                                   f"joint_states (needs {names})", snapshot.goal, resolution)
        if snapshot.goal is None:
            return Outcome.unknown("no_goal", "no goal yet: publish ~/goal or set the goal "
                                   "parameter", None, resolution)
        self._reference = np.asarray([snapshot.start])
        planner = self._planner_for(snapshot)
        query = Query(snapshot.start, snapshot.goal, settings.goal_tolerance)
        result = planner.plan(query, time_budget=settings.planning_timeout,
                              max_joint_velocity=settings.max_joint_velocity)
        workspaces = planner.stage_workspaces(snapshot.start)
        positions = None
        if result.status is Status.FEASIBLE:
            trajectory = result.trajectory
            verdict = verify_trajectory(snapshot.scene, trajectory.positions)
            if not verdict.ok:
                outcome = Outcome.unknown("verification_failed", "the planner's trajectory "
                                          f"fails verification at segment "
                                          f"{verdict.failed_segment}; nothing was published",
                                          snapshot.goal, resolution)
            else:
                positions = trajectory.positions
                self._trajectory_pub.publish(trajectory_to_msg(trajectory, settings.base_frame))
                outcome = outcome_from_result(result, snapshot.goal, resolution)
        else:
            outcome = outcome_from_result(result, snapshot.goal, resolution)
        if positions is not None:
            self._reference = _densify(positions)
        self._last = _LastPlan(snapshot.scene, positions)
        self._trajectory_invalid = ""
        self._publish_markers(snapshot, workspaces, positions)
        return outcome

    def _report(self, outcome: Outcome, snapshot: _Snapshot) -> None:
        self._last_outcome = outcome
        if outcome.status is not Status.FEASIBLE:
            self._infeasibility_pub.publish(
                outcome_status(outcome, self._status_name("planning"), self._hardware_id()))
        # rclpy fixes a log call site's severity on first use: one call per level
        if outcome.status is Status.FEASIBLE:
            self.get_logger().info(outcome.message)
        else:
            self.get_logger().warning(outcome.message)

    def _publish_markers(self, snapshot: _Snapshot, workspaces, positions=None) -> None:
        settings = snapshot.settings
        self._markers_pub.publish(markers_msg(
            settings.base_frame, self.get_clock().now().to_msg(), settings.arm,
            settings.static_obstacles, snapshot.dynamic, snapshot.start, snapshot.goal,
            settings.goal_tolerance, workspaces, positions))

    # ------------------------------------------------------------------ diagnostics

    def _status_name(self, task: str) -> str:
        return f"{self.get_name()}: {task}"

    def _hardware_id(self) -> str:
        arm = self._settings.arm
        return f"planar {arm.n}R arm in {self._settings.base_frame}"

    def _publish_diagnostics(self) -> None:
        """diagnostic_updater style: one status per task, refreshed every period."""
        snapshot = self._snapshot()
        outcome, invalid = self._last_outcome, self._trajectory_invalid
        problems = [self._input_problems[k] for k in sorted(self._input_problems)]
        if invalid:
            planning = DiagnosticStatus(level=DiagnosticStatus.WARN, message=invalid)
        elif outcome is None:
            planning = DiagnosticStatus(level=DiagnosticStatus.OK, message="idle, no plan yet")
        else:
            planning = outcome_status(outcome, "", "")
        planning.name = self._status_name("planning")
        planning.hardware_id = self._hardware_id()

        missing = []
        if snapshot.start is None:
            missing.append("no joint state yet")
        if snapshot.goal is None:
            missing.append("no goal yet")
        inputs = DiagnosticStatus(
            level=DiagnosticStatus.WARN if missing or problems else DiagnosticStatus.OK,
            name=self._status_name("inputs"), hardware_id=self._hardware_id(),
            message="; ".join(missing + problems) or "ok",
            values=key_values([
                ("start", list(snapshot.start) if snapshot.start else "none"),
                ("goal", list(snapshot.goal) if snapshot.goal else "none"),
                ("static_obstacles", len(snapshot.settings.static_obstacles)),
                ("dynamic_obstacles", len(snapshot.dynamic)),
                ("auto_replan", snapshot.settings.auto_replan),
                ("problems", "; ".join(problems) or "none"),
                ("resolution", format_resolution(snapshot.settings.resolution))]))
        array = DiagnosticArray(status=[planning, inputs])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(array)

    def destroy_node(self):
        # a plan in progress finishes first: it publishes through this node's handles
        self._worker.shutdown(wait=True, cancel_futures=True)
        return super().destroy_node()


def main(args=None) -> int:
    rclpy.init(args=args)
    try:
        node = FibrationPlannerNode()
    except (StartupError, ParameterException) as error:
        # bad start-up parameters: one line, no traceback, non-zero exit
        print(f"{NODE_NAME}: invalid parameters: {error}", file=sys.stderr)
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
