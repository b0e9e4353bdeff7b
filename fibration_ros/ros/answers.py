"""Planning answers: run a snapshot through the planning process, publish what comes back (the
trajectory, the status on ~/infeasibility, the markers), and re-check the last trajectory when
the obstacles change. Everything here runs on the scheduler's worker thread."""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from fibration_ros.ros.diagnostics import MarkerPublisher, hardware_id
from fibration_ros.ros.inputs import InputState, Snapshot, remaining_path
from fibration_ros.ros.scheduler import stage_key
from fibration_ros.ros.outcome import NodeReason, Outcome, outcome_from_result, outcome_status
from fibration_ros.ros.start_and_goal import goal_kind, goal_query
from fibration_ros.ros.trajectory_message import trajectory_to_msg
from fibration_ros.ros.planning_process import (PlanJob, PlanningFailure, PlanningProcess,
                                            PlanningTimeout, Preempted, PrepareJob, VerifyJob,
                                            WorkspacesJob)
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scene import Scene
from fibration_ros.core.verify import Verification

# The core answers on its own once its budget is spent; past this much more, the planning
# process is stopped instead (it was building stages, which the budget does not bound).
KILL_GRACE_S = 1.0
# Stage workspaces built ahead of any request (for the markers, and so that the next request
# finds them) may take longer than one plan's budget: a request that needs other stages stops
# them at once, and one that needs these answers on time anyway (scheduler).
BACKGROUND_STAGES_TIMEOUT_S = 120.0


@dataclass
class LastPlan:
    """The trajectory the node published last and the obstacle set it is known to be valid for."""

    scene: Scene  # the obstacle set the trajectory is known to be valid for
    positions: np.ndarray | None  # the published trajectory, None when there was none
    goal: tuple[float, float] | None = None
    settings: object = None  # the Settings it was planned with
    # positions[verified_from:] (and the motions among them) are verified among scene's
    # obstacles: all of a new trajectory, the rest from where the arm was for a kept one
    verified_from: int = 0


@dataclass(frozen=True, eq=False)
class Picture:
    """What ~/markers is to show: the inputs, the trajectory's positions (None: none), and
    whether with the start's stage workspaces (built in the planning process)."""

    snapshot: Snapshot
    positions: np.ndarray | None
    stages: bool


class Answers:
    """Plans and publishes the node's answers (trajectory, ~/infeasibility, markers), keeps the
    last trajectory while it stays valid, and replans when an input change calls for it. Runs on
    the scheduler's worker thread; ``last_outcome`` is read from others."""

    def __init__(self, node, state: InputState, core: PlanningProcess, trajectory_pub,
                 infeasibility_pub, markers: MarkerPublisher):
        self._node, self._state, self._core = node, state, core
        self._trajectory_pub, self._infeasibility_pub = trajectory_pub, infeasibility_pub
        self.markers = markers
        self._last: LastPlan | None = None
        self.last_outcome: Outcome | None = None
        self.trajectory_invalid = ""  # why the last trajectory no longer holds, if it does not
        self._planned_generation = -1  # the input generation of the latest finished plan
        self._markers_due = None  # (snapshot, positions) of an answer whose markers are due
        # (rest, obstacles): the arm's rest of the last trajectory, planned among obstacles,
        # that the latest re-check found blocked; the automatic replan repairs it
        self._blocked_rest: tuple | None = None
        # time.monotonic() of the steps of the refresh now running (for its log line)
        self._steps: dict[str, float] = {}
        # (what they were built for, their StageCells): the markers' last stage workspaces,
        # reused while scene, resolution and start stay (no job, no transfer)
        self._built: tuple | None = None
        # the latest picture for ~/markers, sent or (nobody watching) not
        self._picture: Picture | None = None
        # (inputs, (result, verdict)): the latest decided answer, given again for the very
        # same inputs (seed included), so that two identical calls agree
        self._decided: tuple | None = None
        # the scheduler (its background(run, stages, markers=True)), set by the node once it
        # exists, before any input: an answer's markers are built after its caller is answered
        self.schedule = None

    def refresh(self, changes: set[str], snapshot: Snapshot, stop=None) -> None:
        """After inputs settle: re-check the last trajectory, then replan or just prepare.
        ``stop`` (see PlanningProcess.run) lets a plan request interrupt this; Preempted then
        goes to the scheduler, which runs this again later."""
        timeout = snapshot.settings.planning_timeout + KILL_GRACE_S
        self._steps = {"started": time.monotonic()}
        try:
            ready = snapshot.start is not None and snapshot.goal is not None
            kept = self._recheck(changes, snapshot, timeout, stop)
            self._steps["checked"] = time.monotonic()
            if kept:
                # kept: nothing to replan. The markers show the new obstacles and the kept
                # trajectory, without stage workspaces: those of the old set would be wrong,
                # and building the new ones (often longer than an obstacle's next move) would
                # hold up the answer to that move. The next plan brings them back.
                self._show(Picture(snapshot, self._last.positions, stages=False))
            elif snapshot.settings.auto_replan and ready:
                if snapshot.generation != self._planned_generation:  # not answered already
                    self.plan(snapshot, superseded_drops=True, stop=stop)
            else:
                if snapshot.start is None:
                    self._prepare(snapshot, timeout, stop)
                # with a start, its stage workspaces as an answer's are (the stages then
                # also build ahead of the next request)
                self._show(Picture(snapshot, None, stages=snapshot.start is not None))
        except Preempted:
            raise
        except Exception as error:  # noqa: BLE001 - the node must outlive a core failure
            if not self._node.context.ok():
                return  # shut down mid-computation: nobody is left to tell
            self._node.get_logger().error(f"updating after {sorted(changes)} failed: {error}")

    def _prepare(self, snapshot: Snapshot, timeout: float, stop) -> None:
        """Nothing to plan yet: the planner for these obstacles is built now, not in the first
        plan (paper_5r: about 10 ms of its 50-60 ms). Only a head start: if it fails, the first
        plan builds the planner itself and its answer says what failed."""
        try:
            self._core.run(PrepareJob(snapshot.scene, snapshot.settings.resolution), timeout,
                           stop)
        except Preempted:
            raise
        except (PlanningFailure, PlanningTimeout):
            pass

    def _recheck(self, changes: set[str], snapshot: Snapshot, timeout: float, stop) -> bool:
        """Re-verify the last trajectory against the new obstacles (exactly, under continuous
        motion, in the planning process): the part left from where the arm is, or all of it
        when the arm is not on it. Warns when it collides; True when it is kept: valid, the arm
        on it, and only obstacles changed since it was planned (auto_replan, same goal)."""
        last = self._last
        self._blocked_rest = None
        if last is None or last.positions is None \
                or len(last.positions[0]) != snapshot.settings.arm.n:
            return False
        # an obstacle change back to the set last checked still needs its answer (kept, not a
        # replan); the arm may have moved along since, so the rest is checked again
        if snapshot.scene == last.scene and not (snapshot.settings.auto_replan
                                                 and "obstacles" in changes):
            return False
        rest = None if snapshot.start is None else remaining_path(
            last.positions, snapshot.start, joint_limits=snapshot.settings.arm.joint_limits)
        verdict, joined = self._verify_rest(last, rest, snapshot, timeout, stop)
        if not verdict.ok:
            self._invalidated(snapshot, verdict, rest is not None)
            if rest is not None and snapshot.goal == last.goal and snapshot.settings == last.settings:
                self._blocked_rest = (rest, last.scene.obstacles)
            return False
        keep = (rest is not None and changes <= {"obstacles"} and snapshot.settings.auto_replan
                and snapshot.goal == last.goal and snapshot.settings == last.settings)
        if not keep:
            return False
        self._last = dataclasses.replace(last, scene=snapshot.scene, verified_from=joined)
        # scheduling this check pointed the arm's reference at its start; it follows the
        # kept trajectory again (joint states along it are not a reason to replan)
        self._state.set_reference(last.positions)
        self._planned_generation = snapshot.generation  # answered: no replan for it
        self.trajectory_invalid = ""
        revision = snapshot.obstacles_revision
        self._report(Outcome(
            Status.FEASIBLE, NodeReason.TRAJECTORY_KEPT, f"feasible: the last trajectory is kept: its "
            f"rest from where the arm is was re-verified against obstacles revision {revision} "
            "(no new trajectory, so the controller is not restarted)", snapshot.goal,
            snapshot.settings.resolution,
            evidence={"trajectory": "kept", "verified_for_revision": revision,
                      "verified_from": list(map(float, rest[0]))}), snapshot)
        return True

    def _verify_rest(self, last: LastPlan, rest, snapshot: Snapshot, timeout: float,
                     stop) -> tuple[Verification, int]:
        """The verdict on the rest (all of the trajectory when rest is None) among the new
        obstacles, and the index of the trajectory's positions that the rest rejoins.

        rest[2:] is positions[joined:]: the same numbers, known valid among last.scene's
        obstacles from verified_from on. When the rest rejoins there, only the obstacles not in
        last.scene can make those motions collide (the arm meets a set of obstacles only where
        it meets one of them), so they alone are checked; the first motions, from where the arm
        is onto the trajectory, are new and checked against all."""
        scene = snapshot.scene
        if rest is None:
            return self._core.run(VerifyJob(scene, last.positions), timeout, stop), 0
        joined = len(last.positions) - (len(rest) - 2)
        if scene.arm != last.scene.arm or joined < last.verified_from or len(rest) < 4:
            return self._core.run(VerifyJob(scene, rest), timeout, stop), joined
        deadline = time.monotonic() + timeout
        head = self._core.run(VerifyJob(scene, rest[:3]), timeout, stop)
        known = set(last.scene.obstacles)
        added = tuple(o for o in scene.obstacles if o not in known)
        if not head.ok or not added:
            return head, joined
        tail = self._core.run(VerifyJob(Scene(scene.arm, added), rest[2:]),
                              max(0.0, deadline - time.monotonic()), stop)
        return Verification(tail.ok, min(head.min_clearance, tail.min_clearance),
                            None if tail.ok else tail.failed_segment + 2,
                            head.link_checks + tail.link_checks, tail.detail), joined

    def _invalidated(self, snapshot: Snapshot, verdict, from_arm: bool) -> None:
        segment = verdict.failed_segment
        part = " (its rest from where the arm is)" if from_arm else ""
        self.trajectory_invalid = (f"the last trajectory now collides{part} (segment "
                                   f"{segment}, clearance {verdict.min_clearance:.4f} m)")
        outcome = Outcome.unknown(NodeReason.TRAJECTORY_INVALIDATED,
                                  self.trajectory_invalid + " after an obstacle update",
                                  snapshot.goal, snapshot.settings.resolution,
                                  {"failed_segment": segment,
                                   "min_clearance": verdict.min_clearance})
        self._report(outcome, snapshot)

    def plan(self, snapshot: Snapshot, budget: float | None = None,
             superseded_drops: bool = False, stop=None, claim=None) -> Outcome | None:
        """Plan within ``budget`` s (planning_timeout when None) and report. An automatic
        replan whose inputs changed meanwhile is dropped: the replan for the newer inputs is
        already scheduled, and a controller should not start moving along a path to an old
        goal or around old obstacles. ``claim()`` (a ~/plan request's) is asked right before
        anything is published: when it says no (its caller gave up), nothing is, and this
        returns None. The markers follow as background work, after the caller is answered."""
        began = time.monotonic()
        self._markers_due = None
        self._steps["began"] = began
        try:
            outcome = self._plan(snapshot, budget, superseded_drops, stop, claim)
        except Preempted:
            raise
        except Exception as error:  # noqa: BLE001 - a core failure is an answer, not a crash
            if not self._node.context.ok():
                raise  # shut down mid-plan: its publications failed, nobody is left to tell
            self._node.get_logger().error(f"planner failed: {error!r}")
            outcome = Outcome.unknown(NodeReason.PLANNER_ERROR, f"the planner raised {error!r}",
                                      snapshot.goal, snapshot.settings.resolution)
        if outcome is not None and claim is not None and not claim():
            return None   # its caller gave up on it: nothing goes out
        if outcome is not None:
            self._report(outcome, snapshot)
        if claim is not None and outcome is not None:
            self._log_timing(snapshot, outcome)
        if self._markers_due is not None:
            due, self._markers_due = self._markers_due, None
            self._show(Picture(*due, stages=True))
        return outcome

    def _show(self, picture: Picture) -> None:
        """Make ``picture`` what ~/markers shows: without stage workspaces at once, with them
        as background work after a pause that yields to requests and input changes (the
        scheduler's markers). Nothing is built or sent while ~/markers has no subscriber; one
        that appears gets the latest picture at once (``resend``)."""
        self._picture = picture
        if not self.markers.watched:
            return
        if picture.stages:
            self.schedule.background(lambda stop, yielding: self._publish_markers(
                picture, stop, yielding), stage_key(picture.snapshot), markers=True)
        else:
            self.markers.publish(picture.snapshot, (), picture.positions)

    def resend(self) -> None:
        """A subscriber appeared on ~/markers: the latest picture as soon as the worker is
        free, built now if nobody was watching when it was made (a latched topic's new
        subscriber expects the picture of now). Called from the executor."""
        picture = self._picture
        if picture is not None:
            self.schedule.background(lambda stop, yielding: self._publish_markers(
                picture, stop, yielding), stage_key(picture.snapshot), markers=True,
                delay=0.0)

    def _log_timing(self, snapshot: Snapshot, outcome: Outcome) -> None:
        """Where a ~/plan answer's time went (debug level): from the call (its snapshot) to
        the worker, the plan job in the planning process and the core's share of it, and
        publishing; the caller's future is set right after."""
        steps, now = self._steps, time.monotonic()

        def ms(begin, end) -> str:
            return f"{(end - begin) * 1000:.1f} ms"

        sent, done = steps.get("plan_sent"), steps.get("plan_done")
        parts = [f"waiting {ms(snapshot.taken_at, steps['began'])}"]
        if sent is not None and done is not None and done >= sent:
            parts.append(f"plan job {ms(sent, done)}")
            core = steps.get("core", {})
            parts += [f"core {name} {core[name] * 1000:.1f} ms" for name in
                      ("total", "node_verify") if name in core]
            parts.append(f"publishing {ms(done, now)}")
        elif steps.get("decided"):
            parts.append(f"the same inputs' decided answer given again {ms(steps['began'], now)}")
        parts.append(f"answered {ms(snapshot.taken_at, now)} after the call")
        self._node.get_logger().debug(f"plan timing: {', '.join(parts)}")

    def _workspaces(self, snapshot: Snapshot, timeout: float, stop, yielding) -> tuple:
        """The stage workspaces of the snapshot's start component (StageCells), for the
        markers: the last ones again while scene, resolution and start stay, else from the
        planning process, built one lift per job, stopping (Preempted) between them while a
        request waits (the ones built stay in the planning process's planner)."""
        key = (snapshot.scene, snapshot.settings.resolution, snapshot.start)
        if self._built is not None and self._built[0] == key:
            return self._built[1]
        deadline = time.monotonic() + timeout
        for upto in range(1, snapshot.settings.arm.n):
            if yielding():
                raise Preempted(0.0, f"the markers yield to a request after R_{upto - 1}R")
            if self._core.run(WorkspacesJob(snapshot.scene, snapshot.settings.resolution,
                                            snapshot.start, upto),
                              max(0.05, deadline - time.monotonic()), stop) < upto:
                break   # the start cell is blocked: no stage at all
        if yielding():
            raise Preempted(0.0, "the markers yield to a request")
        built = self._core.run(WorkspacesJob(snapshot.scene, snapshot.settings.resolution,
                                             snapshot.start), max(0.05, deadline - time.monotonic()),
                               stop)
        self._built = (key, built)
        return built

    def _publish_markers(self, picture: Picture, stop, yielding) -> None:
        """The markers of an answer already given: its stage workspaces, or none if they
        cannot be had in time (the answer stands either way). Runs after the caller was
        answered; ``yielding()`` true means a request waits: this stops between its steps
        (Preempted, so the scheduler runs it again unless a newer answer's come first). A
        picture made since (a kept trajectory's, sent at once) replaces this one: drawing
        this later would show an older obstacle set over it."""
        if picture is not self._picture or not self.markers.watched:
            return
        if yielding():
            raise Preempted(0.0, "the markers yield to a request")
        snapshot, built = picture.snapshot, ()
        if picture.stages:
            timeout = max(snapshot.settings.planning_timeout + KILL_GRACE_S,
                          BACKGROUND_STAGES_TIMEOUT_S)
            try:
                built = self._workspaces(snapshot, timeout, stop, yielding)
            except Preempted:
                raise
            except (PlanningTimeout, PlanningFailure) as error:
                if not self._node.context.ok():
                    return
                self._node.get_logger().warning(f"markers without stage workspaces: {error}")
            if yielding():
                raise Preempted(0.0, "the markers yield to a request")
        self.markers.publish(snapshot, built, picture.positions)

    def _plan(self, snapshot: Snapshot, budget: float | None, superseded_drops: bool,
              stop, claim=None) -> Outcome | None:
        settings = snapshot.settings
        budget = settings.planning_timeout if budget is None else budget
        resolution = settings.resolution
        if snapshot.start is None:
            names = ", ".join(settings.arm.joint_names)
            refused = snapshot.joint_state_refused
            why = f"; the latest was refused: {refused}" if refused else ""
            return Outcome.unknown(NodeReason.NO_JOINT_STATE, "no joint state has arrived yet on "
                                   f"joint_states (needs {names}){why}", snapshot.goal,
                                   resolution)
        if snapshot.goal is None:
            return Outcome.unknown(NodeReason.NO_GOAL, "no goal yet: publish ~/goal, ~/goal_pose or "
                                   "~/goal_joints, or set the goal parameter", None, resolution)
        if goal_kind(snapshot.goal) == "joints" and len(snapshot.goal) != settings.arm.n:
            return Outcome.unknown(NodeReason.NO_GOAL, f"the joint goal has {len(snapshot.goal)} joints but the "
                                   f"arm now has {settings.arm.n}: publish ~/goal_joints again", None, resolution)
        query = goal_query(snapshot.start, snapshot.goal, settings)
        robot = settings.robot
        # an automatic replan for an arm on a trajectory the obstacles now block: the core
        # repairs what is left of it before it plans anew
        previous, planned_among = self._blocked_rest if superseded_drops and \
            self._blocked_rest is not None else (None, None)
        # the very inputs of the latest decided answer (feasible or infeasible) get it again:
        # it was verified (or proved) for exactly these, and the caller can reproduce it
        inputs = (snapshot.scene, settings, snapshot.start, snapshot.goal,
                  snapshot.obstacles_revision, snapshot.obstacles_stamp)
        self._steps.pop("plan_sent", None)
        self._steps.pop("plan_done", None)
        self._steps["decided"] = False
        try:
            if previous is None and self._decided is not None and self._decided[0] == inputs:
                result, verdict = self._decided[1]
                self._steps["decided"] = True
            else:
                self._steps["plan_sent"] = time.monotonic()
                result, verdict = self._core.run(
                    PlanJob(snapshot.scene, resolution, query, budget,
                            robot.velocity_limits, robot.max_joint_acceleration,
                            previous, planned_among, seed=settings.seed,
                            scheduled_budget=settings.planning_timeout),
                    budget + KILL_GRACE_S, stop)
                self._steps["plan_done"] = time.monotonic()
                self._steps["core"] = result.stats.get("time_s", {})
                if previous is None and (result.status is Status.INFEASIBLE or (
                        result.status is Status.FEASIBLE and verdict is not None and verdict.ok)):
                    self._decided = (inputs, (result, verdict))
        except Preempted:
            raise
        except PlanningTimeout as timeout:
            waited = "" if budget >= settings.planning_timeout else \
                f" ({budget:.2f} s of it left after waiting for other work)"
            return self.timeout_outcome(snapshot, f"{timeout.reached}{waited}; the planning "
                                        "process was restarted", timeout.reached)
        except PlanningFailure as failure:
            return Outcome.unknown(NodeReason.PLANNER_ERROR, f"the planner failed: {failure}",
                                   snapshot.goal, resolution)
        self._planned_generation = snapshot.generation
        if superseded_drops and snapshot.generation != self._state.generation:
            self._node.get_logger().info("dropped an automatic replan: its inputs changed "
                                         "meanwhile")
            return None
        positions = None
        if result.status is Status.FEASIBLE:
            trajectory = result.trajectory
            if not verdict.ok:
                failed = (f"fails verification at segment {verdict.failed_segment}"
                          if verdict.failed_segment is not None else f"is not verified: {verdict.detail}")
                outcome = Outcome.unknown(NodeReason.VERIFICATION_FAILED, f"the planner's trajectory {failed}; "
                                          "nothing was published", snapshot.goal, resolution)
            elif joints := robot.outside_limits(trajectory.positions):
                outcome = Outcome.unknown(NodeReason.OUTSIDE_JOINT_LIMITS, "the planner's trajectory "
                                          f"leaves the joint limits of {', '.join(joints)}; "
                                          "nothing was published", snapshot.goal, resolution,
                                          {"joints": joints})
            else:
                positions = trajectory.positions
                if claim is not None and not claim():
                    return None   # its caller gave up on it: nothing goes out
                self._trajectory_pub.publish(trajectory_to_msg(trajectory, settings.base_frame,
                                                               robot.joint_offsets))
                outcome = outcome_from_result(result, snapshot.goal, resolution)
                if superseded_drops:
                    self._log_latency(snapshot, result)
        else:
            outcome = outcome_from_result(result, snapshot.goal, resolution)
        if positions is not None:
            self._state.set_reference(positions)
        self._last = LastPlan(snapshot.scene, positions, snapshot.goal, settings)
        self.trajectory_invalid = ""
        self._markers_due = (snapshot, positions)
        return outcome

    def _log_latency(self, snapshot: Snapshot, result) -> None:
        """Where an automatic replan's time went, from the change (its snapshot) to the
        trajectory's publication: waiting for the worker, the re-check of the last
        trajectory, the plan (in the planning process), and the core's share of the plan."""
        steps, now = self._steps, time.monotonic()
        taken = snapshot.taken_at

        def ms(begin: float, end: float) -> str:
            return f"{(end - begin) * 1000:.0f} ms"

        core = result.stats.get("time_s", {})
        parts = [f"{name} {core[name] * 1000:.0f} ms" for name in
                 ("update_obstacles", "repair", "shortcut", "verify", "total", "node_verify")
                 if name in core]
        repair = result.stats.get("repair", {}).get("outcome", "not tried")
        self._node.get_logger().info(
            f"automatic replan for obstacles revision {snapshot.obstacles_revision}: published "
            f"{ms(taken, now)} after the change (waiting {ms(taken, steps.get('started', taken))}, "
            f"re-check {ms(steps.get('started', taken), steps.get('checked', taken))}, plan "
            f"{ms(steps.get('plan_sent', now), steps.get('plan_done', now))}; in the planning "
            f"process: {', '.join(parts)}; repair: {repair})")

    @staticmethod
    def timeout_outcome(snapshot: Snapshot, story: str, reached: str) -> Outcome:
        return Outcome.unknown(
            Reason.TIMEOUT, f"planning did not finish within planning_timeout "
            f"({snapshot.settings.planning_timeout:g} s); reached: {story}", snapshot.goal,
            snapshot.settings.resolution, {"reached": reached})

    def overdue(self, snapshot: Snapshot, reached: str) -> Outcome:
        """The answer for a request whose planning_timeout ran out while the planning process
        was still building the stage workspaces it needs (begun before it came)."""
        outcome = self.timeout_outcome(
            snapshot, f"{reached} (begun before this request; they go on being built, so a "
            "later request can use them)", reached)
        self._report(outcome, snapshot)
        return outcome

    def _report(self, outcome: Outcome, snapshot: Snapshot) -> None:
        # every answer says which inputs it is for
        outcome = dataclasses.replace(outcome, evidence={**outcome.evidence,
                                                         **snapshot.provenance()})
        self.last_outcome = outcome
        # every answer, feasible ones too (level OK): the latched message is the status now,
        # never an old failure that a late subscriber would take for current
        self._infeasibility_pub.publish(outcome_status(
            outcome, f"{self._node.get_name()}: planning", hardware_id(snapshot)))
        # rclpy fixes a log call site's severity on first use: one call per level
        if outcome.status is Status.FEASIBLE:
            self._node.get_logger().info(outcome.message)
        else:
            self._node.get_logger().warning(outcome.message)
