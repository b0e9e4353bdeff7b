"""The ``fibration_planner`` ROS 2 node: obstacles, joint state and a goal in; a verified
JointTrajectory or a diagnostic that says why there is none out.

Threads: input callbacks only validate and record (under ``_lock``); every planner call (stage
workspaces, planning, re-verification) is sent by one worker thread to the planning process
(``planning_process``), which the worker stops when a call overruns planning_timeout, so a long
computation never stalls the executor nor the next request. ``~/plan`` sits in its own
callback group and waits for the worker, while the MultiThreadedExecutor keeps serving the
topics on its other threads.
"""
from __future__ import annotations

import contextlib
import dataclasses
import sys
import threading
from collections import Counter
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
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fibration_ros.conversions import (InputError, Outcome, Settings, format_resolution,
                                       goal_from_point, ignored_joints, key_values,
                                       markers_msg, obstacle_from_polygon, outcome_from_result,
                                       outcome_status, settings_from_parameters,
                                       start_from_joint_state, trajectory_to_msg)
from fibration_ros.planning_process import (PlanJob, PlanningFailure, PlanningProcess,
                                            PlanningTimeout, VerifyJob, WorkspacesJob)
from fibration_ros.result import Status
from fibration_ros.scene import Obstacle, Query, Scene

NODE_NAME = "fibration_planner"
# A burst of obstacle messages (one per obstacle) should cost one replan, not one each.
DEBOUNCE_S = 0.2
DIAGNOSTICS_PERIOD_S = 1.0
# How far (rad, any joint) the measured start may be from the planned path before the last
# plan no longer describes where the arm is.
START_DEVIATION_RAD = 0.05
# The core answers on its own once its budget is spent; past this much more, the planning
# process is stopped instead (it was building stages, which the budget does not bound).
KILL_GRACE_S = 1.0
# ~/plan waits this much beyond planning_timeout: for jobs queued ahead of it (each bounded by
# planning_timeout + KILL_GRACE_S) and for a planning process restarted after a timeout.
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
    _Spec("planning_timeout", 5.0, "time budget of one plan, stage workspaces included (s)",
          floating_range=(0.05, 600.0)),
    _Spec("max_obstacles", 256, "dynamic obstacles kept at most; further new ids are refused",
          integer_range=(1, 100000)),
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
    # which obstacle set this is: the count of accepted obstacle changes, and the header stamp
    # of the latest accepted ~/obstacles message ("none" before any)
    obstacles_revision: int
    obstacles_stamp: str
    generation: int  # of the inputs: a refresh job for an older one is superseded

    @property
    def scene(self) -> Scene:
        return Scene(self.settings.arm, self.settings.static_obstacles + self.dynamic)

    def provenance(self) -> dict:
        return {"obstacles_revision": self.obstacles_revision,
                "obstacles_stamp": self.obstacles_stamp,
                "start": list(self.start) if self.start is not None else "none"}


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


def _stamp_text(stamp) -> str:
    return f"{stamp.sec}.{stamp.nanosec:09d}"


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
        self._obstacles_revision = 0
        self._obstacles_stamp = "none"
        self._start: tuple[float, ...] | None = None
        self._ignored_joints: list[str] = []
        self._goal = settings.goal
        self._changes: set[str] = set()
        self._generation = 0  # bumped by every input change that may call for a replan
        self._last: _LastPlan | None = None
        # where the arm was meant to be for the latest plan (its path, or its start while it
        # runs): joint states far from it mean the arm left the plan. Set under the lock when
        # a plan is scheduled, so the joint states that follow compare with that plan's start.
        self._reference: np.ndarray | None = None
        self._last_outcome: Outcome | None = None
        self._markers_key = None  # what the latest ~/markers showed
        # input -> why its latest message was refused (cleared by the next accepted one), and
        # the refusals since the last /diagnostics message, so that even one bad message in a
        # good stream shows up there once
        self._input_problems: dict[str, str] = {}
        self._recent_problems: dict[str, str] = {}
        self._refused: Counter = Counter()
        self._trajectory_invalid = ""  # why the last trajectory no longer holds, if it does not
        self._pending_validation: Settings | None = None
        self._core = PlanningProcess()  # used by the worker thread; closed at shutdown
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
        with self._lock:
            new = self._input_problems.get(source) != problem
            self._input_problems[source] = self._recent_problems[source] = problem
            self._refused[source] += 1
        # a new complaint is logged at once; a stream repeating it, every few seconds
        # (rclpy fixes a call site's throttling on first use: one call site each)
        if new:
            self.get_logger().warning(problem)
        else:
            self.get_logger().warning(problem, throttle_duration_sec=5.0)

    def _accept(self, source: str) -> None:
        with self._lock:
            self._input_problems.pop(source, None)

    def _mark_changed(self, what: str) -> None:
        with self._lock:
            self._changes.add(what)
            self._generation += 1
        self._debounce.reset()

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        try:
            key, obstacle = obstacle_from_polygon(msg, self._settings.base_frame)
        except InputError as error:
            self._reject("obstacles", f"ignored obstacle: {error}")
            return
        with self._lock:
            limit = self._settings.max_obstacles
            full = obstacle is not None and key not in self._dynamic \
                and len(self._dynamic) >= limit
            if obstacle is None:
                known = self._dynamic.pop(key, None) is not None
            elif not full:
                self._dynamic[key] = obstacle
            if not full and (obstacle is not None or known):
                self._obstacles_revision += 1
                self._obstacles_stamp = _stamp_text(msg.header.stamp)
        if full:
            self._reject("obstacles", f"ignored obstacle id {key}: already {limit} dynamic "
                         "obstacles (max_obstacles); replace or remove known ids")
            return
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
        names = self._settings.arm.joint_names
        try:
            start = start_from_joint_state(msg, names)
        except InputError as error:
            self._reject("joint_states", f"ignored joint state: {error}")
            return
        self._accept("joint_states")
        with self._lock:
            first = self._start is None
            self._start = start
            self._ignored_joints = ignored_joints(msg, names)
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
                self._obstacles_revision += 1
        if removed:
            self._mark_changed("obstacles")
        response.success = True
        response.message = (f"removed {removed} dynamic obstacles; {static} static obstacles "
                            "from obstacles_file stay")
        return response

    def _snapshot_locked(self) -> _Snapshot:
        return _Snapshot(self._settings, tuple(self._dynamic[k] for k in sorted(self._dynamic)),
                         self._start, self._goal, self._obstacles_revision,
                         self._obstacles_stamp, self._generation)

    def _snapshot(self, to_plan: bool = False) -> _Snapshot:
        """A copy of the inputs; ``to_plan``: a plan from its start is about to be scheduled."""
        with self._lock:
            snapshot = self._snapshot_locked()
            if to_plan and snapshot.start is not None and snapshot.goal is not None:
                self._reference = np.asarray([snapshot.start])
            return snapshot

    # ------------------------------------------------------------------ planning

    def _on_plan(self, request, response):
        snapshot = self._snapshot(to_plan=True)
        future: Future = self._worker.submit(self._plan_job, snapshot)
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
        with self._lock:
            changes, self._changes = self._changes, set()
            auto = self._settings.auto_replan
        self._worker.submit(self._refresh_job, changes, self._snapshot(to_plan=auto))

    def _core_timeout(self, snapshot: _Snapshot) -> float:
        return snapshot.settings.planning_timeout + KILL_GRACE_S

    def _stage_workspaces(self, snapshot: _Snapshot):
        return self._core.run(WorkspacesJob(snapshot.scene, snapshot.settings.resolution,
                                            snapshot.start), self._core_timeout(snapshot))

    def _refresh_job(self, changes: set[str], snapshot: _Snapshot) -> None:
        """After inputs settle: re-check the last trajectory, then replan or just prepare."""
        try:
            last = self._last
            if last is not None and last.positions is not None and snapshot.scene != last.scene \
                    and len(last.positions[0]) == snapshot.settings.arm.n:
                verdict = self._core.run(VerifyJob(snapshot.scene, last.positions),
                                         self._core_timeout(snapshot))
                if not verdict.ok:
                    self._invalidated(snapshot, verdict)
            ready = snapshot.start is not None and snapshot.goal is not None
            if snapshot.settings.auto_replan and ready:
                self._plan_job(snapshot, superseded_drops=True)
            elif snapshot.start is not None:
                self._publish_markers(snapshot, self._stage_workspaces(snapshot))
            else:
                self._publish_markers(snapshot, ())
        except Exception as error:  # noqa: BLE001 - the node must outlive a core failure
            if not self.context.ok():
                return  # shut down mid-computation: nobody is left to tell
            self.get_logger().error(f"updating after {sorted(changes)} failed: {error}")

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

    def _plan_job(self, snapshot: _Snapshot, superseded_drops: bool = False) -> Outcome:
        """Plan and report. An automatic replan whose inputs changed meanwhile is dropped:
        the replan for the newer inputs is already scheduled, and a controller should not
        start moving along a path to an old goal or around old obstacles."""
        try:
            outcome = self._plan(snapshot, superseded_drops)
        except Exception as error:  # noqa: BLE001 - a core failure is an answer, not a crash
            if not self.context.ok():
                raise  # shut down mid-plan: its publications failed, nobody is left to tell
            self.get_logger().error(f"planner failed: {error!r}")
            outcome = Outcome.unknown("planner_error", f"the planner raised {error!r}",
                                      snapshot.goal, snapshot.settings.resolution)
        if outcome is not None:
            self._report(outcome, snapshot)
        return outcome

    def _plan(self, snapshot: _Snapshot, superseded_drops: bool) -> Outcome | None:
        settings = snapshot.settings
        resolution = settings.resolution
        if snapshot.start is None:
            names = ", ".join(settings.arm.joint_names)
            refused = self._input_problems.get("joint_states")
            why = f"; the latest was refused: {refused}" if refused else ""
            return Outcome.unknown("no_joint_state", "no joint state has arrived yet on "
                                   f"joint_states (needs {names}){why}", snapshot.goal,
                                   resolution)
        if snapshot.goal is None:
            return Outcome.unknown("no_goal", "no goal yet: publish ~/goal or set the goal "
                                   "parameter", None, resolution)
        query = Query(snapshot.start, snapshot.goal, settings.goal_tolerance)
        try:
            result, workspaces, verdict = self._core.run(
                PlanJob(snapshot.scene, resolution, query, settings.planning_timeout,
                        settings.max_joint_velocity), self._core_timeout(snapshot))
        except PlanningTimeout as timeout:
            return Outcome.unknown(
                "timeout", f"planning did not finish within planning_timeout "
                f"({settings.planning_timeout:g} s); reached: {timeout.reached}; the planning "
                "process was restarted", snapshot.goal, resolution,
                {"reached": timeout.reached})
        except PlanningFailure as failure:
            return Outcome.unknown("planner_error", f"the planner failed: {failure}",
                                   snapshot.goal, resolution)
        if superseded_drops and snapshot.generation != self._generation:
            self.get_logger().info("dropped an automatic replan: its inputs changed meanwhile")
            return None
        positions = None
        if result.status is Status.FEASIBLE:
            trajectory = result.trajectory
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
        # every answer says which inputs it is for
        outcome = dataclasses.replace(outcome, evidence={**outcome.evidence,
                                                         **snapshot.provenance()})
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
        # Repeated requests on unchanged inputs give the same picture: building and sending
        # tens of thousands of workspace cells again would only cost time (latched anyway).
        key = (snapshot.scene, settings.resolution, settings.base_frame,
               settings.goal_tolerance, snapshot.start, snapshot.goal, len(workspaces),
               None if positions is None else positions.tobytes())
        if key == self._markers_key:
            return
        self._markers_key = key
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
        with self._lock:
            snapshot = self._snapshot_locked()
            reported = {**self._recent_problems, **self._input_problems}
            self._recent_problems = {}
            refused = dict(self._refused)
            ignored = list(self._ignored_joints)
        outcome, invalid = self._last_outcome, self._trajectory_invalid
        problems = [reported[k] for k in sorted(reported)]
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
                ("obstacles_revision", snapshot.obstacles_revision),
                ("obstacles_stamp", snapshot.obstacles_stamp),
                ("auto_replan", snapshot.settings.auto_replan),
                ("problems", "; ".join(problems) or "none"),
                ("ignored_joints", ignored or "none"),
                ("refused_messages", refused or "none"),
                ("resolution", format_resolution(snapshot.settings.resolution))]))
        array = DiagnosticArray(status=[planning, inputs])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(array)

    def destroy_node(self):
        # Killing the planning process ends a long core call at once; the worker then sees it
        # fail, and finishes its job before the node's handles go.
        self._core.close()
        self._worker.shutdown(wait=True, cancel_futures=True)
        self._core.discard()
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
