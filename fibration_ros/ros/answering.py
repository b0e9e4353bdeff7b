"""What the node's worker does for each of its jobs: a ~/plan request's plan, the refresh after
inputs settle (the last trajectory re-checked, then a replan or the planner prepared), an
answer's markers. Each asks the planning session (in the planning process) and sends what comes
back (``publisher``, ``pictures``); every planning decision is the session's.

Each job takes its termination condition (``cancelled``: a request that cannot wait, newer
inputs, a shutdown), asked between its session calls and handed to each (Cancelled then).
"""
from __future__ import annotations

import time

from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.planner.deadline import Budget
from fibration_ros.planner.plan_request import PlanRequest
from fibration_ros.planner.planning_process import (KILL_GRACE_S, Cancelled, PlanningFailure,
                                                    PlanningProcess, PlanningTimeout)
from fibration_ros.planner.recheck import Verdict
from fibration_ros.planner.session import RecheckRequest
from fibration_ros.ros import node_outcomes
from fibration_ros.ros.answer_timing import AnswerTiming
from fibration_ros.ros.input_state import InputState, Snapshot
from fibration_ros.ros.outcome import Outcome, OutcomeMessages, outcome_messages
from fibration_ros.ros.pictures import Picture, Pictures
from fibration_ros.ros.publisher import OutcomePublisher
from fibration_ros.ros.start_and_goal import goal_query

# Stage workspaces built for the markers may take longer than one plan's budget: a request
# that comes stops them between lifts, and they are built again afterwards.
BACKGROUND_STAGES_TIMEOUT_S = 120.0


def plan_request(snapshot: Snapshot, budget: Budget) -> PlanRequest:
    """The session's request for the inputs of ``snapshot`` (a start and a goal)."""
    settings = snapshot.settings
    return PlanRequest(snapshot.scene, settings.resolution, goal_query(snapshot.start, snapshot.goal, settings),
                       settings.robot.velocity_limits, settings.robot.max_joint_acceleration, settings.seed,
                       settings.robot.max_joint_jerk, budget, occupancy=snapshot.occupancy)


class Answering:
    """The worker's jobs (one thread: the worker's). ``plan`` and ``refresh`` return the
    picture whose stage cells are due (None: none), which the worker draws later (``markers``)."""

    def __init__(self, node, state: InputState, process: PlanningProcess, publisher: OutcomePublisher,
                 pictures: Pictures):
        self._node, self._state, self._process = node, state, process
        self._publisher, self._pictures = publisher, pictures
        self._planned_generation = -1  # the input generation of the latest finished plan
        self.timing = AnswerTiming(node.get_logger())

    def busy(self, snapshot: Snapshot, why: str) -> OutcomeMessages:
        """The messages of a request that gets no plan (none of them is sent: no planning status)."""
        return outcome_messages(node_outcomes.busy(snapshot, why), snapshot, self._node.get_name())

    def overdue(self, snapshot: Snapshot, reached: str) -> OutcomeMessages:
        """The answer for a request whose planning_timeout ran out while the planning process
        was still building the stage workspaces it needs (begun before it came); sent."""
        return self._publisher.publish(node_outcomes.timeout(
            snapshot, f"{reached} (begun before this request; they go on being built, so a later request "
            "can use them)", reached), snapshot)

    def plan(self, snapshot: Snapshot, budget: Budget, automatic: bool = False,
             cancelled: TerminationCondition = never) -> tuple[OutcomeMessages, Picture | None]:
        """Plan for ``snapshot`` within ``budget`` and send the answer (its messages are
        returned): a request's, or (``automatic``) the replan after inputs changed, which first
        repairs the rest of the last trajectory when the latest re-check found it blocked."""
        self.timing.began()
        outcome = node_outcomes.missing_inputs(snapshot)
        if outcome is not None:
            return self._publisher.publish(outcome, snapshot), None
        try:
            outcome = self._planned(snapshot, budget, automatic, cancelled)
        except Cancelled:
            raise
        except Exception as error:  # noqa: BLE001 - a core failure is an answer, not a crash
            if not self._node.context.ok():
                raise  # shut down mid-plan: its publications failed, nobody is left to tell
            self._node.get_logger().error(f"planner failed: {error!r}")
            outcome = node_outcomes.planner_error(snapshot, f"the planner raised {error!r}")
        messages = self._publisher.publish(outcome, snapshot)
        self._planned_generation = snapshot.generation
        positions = None if outcome.trajectory is None else outcome.trajectory.positions
        if positions is not None:
            self._state.set_reference(positions)
            if automatic:
                self.timing.log_replan(snapshot)
        if not automatic:
            self.timing.log_answer(snapshot)
        return messages, self._pictures.show(Picture(snapshot, positions, stages=True, marked=outcome.marked_cells))

    def _planned(self, snapshot: Snapshot, budget: Budget, automatic: bool,
                 cancelled: TerminationCondition) -> Outcome:
        """The session's answer as an outcome (a timeout's or a failure's when it gave none)."""
        left = budget.wall_left()
        try:
            answer = self.timing.plan_call(lambda: self._process.call(
                "replan" if automatic else "plan", plan_request(snapshot, budget),
                wall_deadline=budget.wall_deadline, stop=cancelled))
        except PlanningTimeout as timeout:
            waited = "" if left >= snapshot.settings.planning_timeout - 1e-3 else \
                f" ({left:.2f} s of it left after waiting for other work)"
            return node_outcomes.timeout(snapshot, f"{timeout.reached}{waited}; the planning "
                                         "process was restarted", timeout.reached)
        except PlanningFailure as failure:
            return node_outcomes.planner_error(snapshot, f"the planner failed: {failure}")
        self._publisher.invalidated("")   # the session answered: its last plan is this one
        return Outcome.of_result(answer.result, snapshot.goal, snapshot.settings.resolution)

    def refresh(self, changes: set[str], snapshot: Snapshot, cancelled: TerminationCondition) -> Picture | None:
        """After inputs settle: the session re-checks the last trajectory (its verdict sent at
        once), then, with auto_replan and the inputs to plan for, replans unless these inputs
        were answered already; without a start yet, it prepares the planner."""
        self.timing.refresh_began()
        try:
            return self._refresh(changes, snapshot, cancelled)
        except Cancelled:
            raise
        except Exception as error:  # noqa: BLE001 - the node must outlive a core failure
            if self._node.context.ok():   # else shut down mid-computation: nobody is left to tell
                self._node.get_logger().error(f"updating after {sorted(changes)} failed: {error}")
            return None

    def _refresh(self, changes: set[str], snapshot: Snapshot, cancelled: TerminationCondition) -> Picture | None:
        settings = snapshot.settings
        ready = node_outcomes.missing_inputs(snapshot) is None
        budget = Budget.starting_now(settings.planning_timeout)
        check = RecheckRequest(snapshot.scene, snapshot.start, plan_request(snapshot, budget) if ready else None,
                               frozenset(changes), settings.auto_replan, occupancy=snapshot.occupancy)
        recheck = self._process.call("recheck", check, wall_deadline=budget.wall_deadline + KILL_GRACE_S,
                                     stop=cancelled)
        self.timing.checked()
        if recheck.verdict is Verdict.KEPT:
            # the kept trajectory's reference again (joint states along it are no reason to
            # replan); the markers show the new obstacles and it, without stage workspaces:
            # those of the old set would be wrong, and building the new ones would hold up the
            # answer to the obstacles' next move. The next plan brings them back.
            self._state.set_reference(recheck.positions)
            self._planned_generation = snapshot.generation
            self._publisher.invalidated("")
            self._publisher.publish(node_outcomes.trajectory_kept(snapshot, recheck), snapshot)
            return self._pictures.show(Picture(snapshot, recheck.positions, stages=False))
        if recheck.verdict is Verdict.INVALIDATED:
            self._publisher.invalidated(node_outcomes.invalidation(recheck))
            self._publisher.publish(node_outcomes.trajectory_invalidated(snapshot, recheck), snapshot)
        if cancelled():
            raise Cancelled("newer work came after the re-check")
        answered = snapshot.generation == self._planned_generation
        if settings.auto_replan and ready:
            return None if answered else self.plan(snapshot, budget, automatic=True, cancelled=cancelled)[1]
        if snapshot.start is None:
            self._prepare(snapshot, budget, cancelled)
        if answered:
            return None   # a ~/plan answer for these very inputs came first: its picture shows them
        # with a start, its stage workspaces as an answer's are (they then also build ahead
        # of the next request)
        return self._pictures.show(Picture(snapshot, None, stages=snapshot.start is not None))

    def _prepare(self, snapshot: Snapshot, budget: Budget, cancelled: TerminationCondition) -> None:
        """Nothing to plan yet: the planner for these obstacles is built now, not in the first
        plan. Only a head start: if it fails, the first plan builds the planner itself and its
        answer says what failed."""
        try:
            self._process.call("prepare", snapshot.scene, snapshot.settings.resolution, occupancy=snapshot.occupancy,
                               wall_deadline=budget.wall_deadline + KILL_GRACE_S, stop=cancelled)
        except (PlanningFailure, PlanningTimeout):
            pass

    def markers(self, picture: Picture, cancelled: TerminationCondition) -> None:
        """The markers of an answer already given, with its stage workspaces, or without when
        they cannot be had in time (the answer stands either way)."""
        if not self._pictures.current(picture):
            return
        cells = self._pictures.cells_for(picture)
        if cells is None:
            settings = picture.snapshot.settings
            until = time.monotonic() + max(settings.planning_timeout + KILL_GRACE_S, BACKGROUND_STAGES_TIMEOUT_S)
            try:
                cells = self._process.call("stage_cells", picture.snapshot.scene, settings.resolution,
                                           picture.snapshot.start, until=until, occupancy=picture.snapshot.occupancy,
                                           wall_deadline=until, stop=cancelled)
            except (PlanningTimeout, PlanningFailure) as error:
                if not self._node.context.ok():
                    return
                self._node.get_logger().warning(f"markers without stage workspaces: {error}")
                cells = ()
        if self._pictures.current(picture):
            self._pictures.draw(picture, cells)
