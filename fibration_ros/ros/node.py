"""The ``fibration_planner`` ROS 2 node: obstacles, joint state and a goal in; a verified
JointTrajectory or a diagnostic that says why there is none out.

The node converts messages, publishes and holds parameters; every planning decision is the
planning session's (planner/session), which runs in the planning process. The flow of one
``~/plan`` call, down the layers:

    _on_plan (an executor thread)      the inputs' snapshot and the call's Budget
    -> Worker.answer                   queued, shared with identical calls, waited for
    -> Answering.plan (the worker)     the session's request
    -> PlanningProcess.call            to the child process, stopped by its termination condition
    -> PlanningSession.plan            the decided answer again, or the planner's
    -> FibrationPlanner.plan           the query run, on the budget's work clock
    <- the outcome, published (OutcomePublisher), then the caller's response

Each ``~/plan`` call waits for its answer on an executor thread of its own (a reentrant group;
the executor has a thread for each of MAX_CONCURRENT_CALLS callers plus the inputs'), and a
caller beyond that is answered ``busy`` at once, so waiting callers can never starve the
inputs. Nothing received is trusted: sizes are bounded before anything is read or
deserialized, files only as regular files of bounded size (package:// inside its package), and
refusals of obstacles_file read the same whether or not a file exists.
"""
from __future__ import annotations

import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.planning_process import PlanningProcess
from fibration_ros.ros import node_outcomes
from fibration_ros.ros import parameters as node_parameters
from fibration_ros.ros.answering import Answering
from fibration_ros.ros.diagnostics import diagnostics_array
from fibration_ros.ros.field_checks import InputError
from fibration_ros.ros.input_callbacks import InputCallbacks
from fibration_ros.ros.input_state import InputState
from fibration_ros.ros.obstacles_file import ObstaclesFileError
from fibration_ros.ros.outcome import format_resolution, outcome_messages
from fibration_ros.ros.parameters import StartupError
from fibration_ros.ros.pictures import MarkerPublisher, Pictures
from fibration_ros.ros.publisher import OutcomePublisher
from fibration_ros.ros.settings import Settings, settings_from_parameters
from fibration_ros.ros.worker import Worker

NODE_NAME = "fibration_planner"
DIAGNOSTICS_PERIOD_S = 1.0
# Requests DDS keeps for ~/plan before the node takes them (it takes them at once, as it
# never blocks on one): deep enough for any burst a client would send.
PLAN_QUEUE_DEPTH = 1000
# ~/plan callers waiting at once at most (each holds an executor thread); more are told busy.
MAX_CONCURRENT_CALLS = 64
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
        self._response_lock = threading.Lock()
        self._last_response = 0.0
        self._calls_lock = threading.Lock()
        self._calls = 0  # ~/plan callers waiting now
        # the node's own timers time its work, not the robot's: they run under use_sim_time
        # before /clock ticks (a simulator that starts paused)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._process = PlanningProcess()
        self._worker = self._create_outputs()
        self._inputs = InputCallbacks(self, self._state, self._worker, self._steady)
        self._start_planning_process()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, callback_group=self._inputs.group,
                          clock=self._steady)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._inputs.mark_changed("settings")   # the first picture for ~/markers: the static scene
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

    def _create_outputs(self) -> Worker:
        """Publishers, the parts that answer through them, and the worker that runs them."""
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        # no QoS event handlers of its own on a publisher (a subscriber that asks for what it
        # cannot offer is warned on its own side): each is one more entity every wake-up of the
        # executor goes through
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        self._publisher = OutcomePublisher(
            self, self.create_publisher(JointTrajectory, "~/trajectory", 10, event_callbacks=quiet),
            self.create_publisher(DiagnosticStatus, "~/infeasibility", latched, event_callbacks=quiet))
        # a new subscriber of ~/markers gets the latest picture, which nobody may have watched
        matched = PublisherEventCallbacks(matched=self._on_markers_matched, use_default_callbacks=False)
        self._pictures = Pictures(MarkerPublisher(self.create_publisher(MarkerArray, "~/markers", latched,
                                                                        event_callbacks=matched),
                                                  self.get_clock()))
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10, event_callbacks=quiet)
        answering = Answering(self, self._state, self._process, self._publisher, self._pictures)
        return Worker(answering, self._process)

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
        self._inputs.mark_changed("goal" if goal_changed else "settings")

    # ------------------------------------------------------------------ planning

    def _start_planning_process(self) -> None:
        """~/plan is offered once the planning process is ready (its kernels prepared), so a
        client's wait_for_service covers the first start's compilation and no plan pays for it."""
        self._plan_service = None
        self._process.start()
        self._preparing_since = time.monotonic()
        self.get_logger().info("preparing the planning process (loading the search kernels, or "
                               "compiling them on an install's first run); ~/plan is offered when "
                               "it is ready")
        self._offer_plan = self.create_timer(READY_POLL_S, self._offer_plan_when_ready,
                                             callback_group=self._inputs.group, clock=self._steady)

    def _offer_plan_when_ready(self) -> None:
        if self._process.preparing or self._plan_service is not None:
            return
        self._offer_plan.cancel()
        self._plan_service = self.create_service(
            Trigger, "~/plan", self._on_plan, callback_group=ReentrantCallbackGroup(),
            qos_profile=QoSProfile(depth=PLAN_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        took = time.monotonic() - self._preparing_since
        if self._process.preparation:
            self.get_logger().info(f"planning process ready after {took:.1f} s "
                                   f"({self._process.preparation}); offering ~/plan")
        else:   # it failed to start: ~/plan is offered all the same, and answers say why
            self.get_logger().error(f"the planning process did not become ready after {took:.1f} s; "
                                    "offering ~/plan, whose answers say what failed")

    def planner_state(self) -> str:
        """For /diagnostics: preparing (and for how long), or how the kernels were prepared."""
        if self._plan_service is None:
            return f"preparing ({time.monotonic() - self._preparing_since:.1f} s so far)"
        return f"ready ({self._process.preparation or 'failed to start'})"

    def _on_plan(self, request, response):
        snapshot = self._state.snapshot(to_plan=True)
        budget = Budget.starting_now(snapshot.settings.planning_timeout)
        with self._calls_lock:
            admitted = self._calls < MAX_CONCURRENT_CALLS
            self._calls += admitted
        if not admitted:
            messages = self._busy(snapshot, f"{MAX_CONCURRENT_CALLS} callers are already waiting; try again")
        else:
            try:
                messages = self._worker.answer(snapshot, budget)
            except Exception as error:  # noqa: BLE001 - every caller gets an answer
                messages = self._busy(snapshot, f"no answer ({error!r})")
            finally:
                with self._calls_lock:
                    self._calls -= 1
        response.success, response.message = messages.success, messages.response
        with self._response_lock:
            time.sleep(max(0.0, self._last_response + RESPONSE_GAP_S - time.monotonic()))
            self._last_response = time.monotonic()
        return response

    def _busy(self, snapshot, why: str):
        return outcome_messages(node_outcomes.busy(snapshot, why), snapshot, self.get_name())

    def _on_markers_matched(self, status) -> None:
        picture = self._pictures.latest
        if status.current_count_change > 0 and picture is not None:
            # a latched topic's new subscriber expects the picture of now, at once
            if self._pictures.show(picture) is not None:
                self._worker.markers(picture, delay=0.0)

    # ------------------------------------------------------------------ diagnostics

    def _publish_diagnostics(self) -> None:
        snapshot, problems, refused, ignored = self._state.report()
        self._diagnostics_pub.publish(diagnostics_array(
            self.get_name(), self.get_clock().now().to_msg(), snapshot, problems, refused,
            ignored, self._publisher.status, self._publisher.trajectory_invalid,
            self.planner_state()))

    def destroy_node(self):
        self._worker.close()
        return super().destroy_node()
