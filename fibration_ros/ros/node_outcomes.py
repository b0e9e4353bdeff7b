"""The node's answers that are no planner result: no joint state or goal yet, busy, a planning
process that failed or overran, a kept or an invalidated last trajectory. Each is an ``Outcome``
whose message starts with its status word."""
from __future__ import annotations

from fibration_ros.core.result import Reason, Status
from fibration_ros.planner.recheck import Recheck
from fibration_ros.ros.outcome import Outcome
from fibration_ros.ros.start_and_goal import goal_kind


def missing_inputs(snapshot) -> Outcome | None:
    """``unknown`` when the snapshot (input_state.Snapshot) cannot be planned for: no joint
    state, no goal, or a joint goal for another number of joints; None when it can."""
    settings = snapshot.settings
    resolution = settings.resolution
    if snapshot.start is None:
        names = ", ".join(settings.arm.joint_names)
        refused = snapshot.joint_state_refused
        why = f"; the latest was refused: {refused}" if refused else ""
        return Outcome.unknown(Reason.NO_JOINT_STATE, "no joint state has arrived yet on "
                               f"joint_states (needs {names}){why}", snapshot.goal, resolution)
    if snapshot.goal is None:
        return Outcome.unknown(Reason.NO_GOAL, "no goal yet: publish ~/goal, ~/goal_pose or "
                               "~/goal_joints, or set the goal parameter", None, resolution)
    if goal_kind(snapshot.goal) == "joints" and len(snapshot.goal) != settings.arm.n:
        return Outcome.unknown(Reason.NO_GOAL, f"the joint goal has {len(snapshot.goal)} joints but the "
                               f"arm now has {settings.arm.n}: publish ~/goal_joints again", None, resolution)
    return None


def busy(snapshot, why: str) -> Outcome:
    """A request that gets no plan (it is not reported on ~/infeasibility: no planning status)."""
    return Outcome.unknown(Reason.BUSY, f"busy: {why}", snapshot.goal, snapshot.settings.resolution)


def timeout(snapshot, story: str, reached: str) -> Outcome:
    """The planning process did not answer in time and was restarted."""
    return Outcome.unknown(
        Reason.TIMEOUT, f"planning did not finish within planning_timeout "
        f"({snapshot.settings.planning_timeout:g} s); reached: {story}", snapshot.goal,
        snapshot.settings.resolution, {"reached": reached})


def planner_error(snapshot, what: str) -> Outcome:
    return Outcome.unknown(Reason.PLANNER_ERROR, what, snapshot.goal, snapshot.settings.resolution)


def trajectory_kept(snapshot, recheck: Recheck) -> Outcome:
    """``feasible``: the last trajectory's rest from where the arm is holds among the new
    obstacles; no new trajectory is sent, so the controller is not restarted."""
    revision = snapshot.obstacles_revision
    return Outcome(
        Status.FEASIBLE, Reason.TRAJECTORY_KEPT, f"feasible: the last trajectory is kept: its "
        f"rest from where the arm is was re-verified against obstacles revision {revision} "
        "(no new trajectory, so the controller is not restarted)", snapshot.goal,
        snapshot.settings.resolution,
        evidence={"trajectory": "kept", "verified_for_revision": revision,
                  "verified_from": list(recheck.rejoined_at)})


def invalidation(recheck: Recheck) -> str:
    """Why the last trajectory no longer holds (/diagnostics says it until the next answer)."""
    part = " (its rest from where the arm is)" if recheck.from_arm else ""
    return (f"the last trajectory now collides{part} (segment {recheck.failed_segment}, "
            f"clearance {recheck.min_clearance:.4f} m)")


def trajectory_invalidated(snapshot, recheck: Recheck) -> Outcome:
    return Outcome.unknown(Reason.TRAJECTORY_INVALIDATED, invalidation(recheck) + " after an obstacle update",
                           snapshot.goal, snapshot.settings.resolution,
                           {"failed_segment": recheck.failed_segment, "min_clearance": recheck.min_clearance})
