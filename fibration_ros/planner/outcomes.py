"""The PlanResults a query run answers with, and the lines that say what each level of the
run left undecided."""
from __future__ import annotations

import numpy as np

from fibration_ros.core.result import Certificate, PlanResult, Reason, Status
from fibration_ros.core.scene import Arm, Query


def infeasible(arm: Arm, certificate: Certificate, query: Query | None = None) -> PlanResult:
    """``infeasible`` with its certificate, the message naming the stage and the rule (and the
    goal's kind when it is a pose or a joint goal)."""
    kind = "" if query is None or query.kind == "point" else f", {query.kind} goal"
    return PlanResult(Status.INFEASIBLE, arm.joint_names, certificate=certificate,
                      message=f"infeasible: {certificate.explanation} "
                              f"[stage {certificate.stage}, {certificate.reason.value}{kind}]")


def start_in_near_contact(arm: Arm, tried: list[dict], float_clearances: np.ndarray,
                          certain: np.ndarray) -> PlanResult:
    """Neither free nor colliding: a link lies within the float positions' and distances'
    rounding of an obstacle without meeting it, where no computed clearance decides (noted in
    ``tried``)."""
    link = int(np.argmin(certain))
    bound = float(float_clearances[link] - certain[link])
    tried.append({"outcome": f"link {link + 1} of the start is within {bound:.2g} m (float rounding) "
                             f"of an obstacle: neither free nor colliding"})
    return PlanResult(Status.UNKNOWN, arm.joint_names, unknown_reason=Reason.START_IN_NEAR_CONTACT, tried=tried,
                      message=f"unknown: {tried[-1]['outcome']}")


def unknown(arm: Arm, tried: list[dict], search_summary: dict, timed_out: bool) -> PlanResult:
    """``unknown`` (timeout, or the search exhausted before it) with what each resolution tried
    and how far the search came."""
    summary = search_summary
    reason = Reason.TIMEOUT if timed_out else Reason.SEARCH_EXHAUSTED
    stages = "; ".join(tried_line(t) for t in tried)
    undecided = (f"search: {summary['start_tree_nodes']} start-side and {summary['goal_tree_nodes']} goal-side "
                 f"nodes, {summary['goal_configurations']} goal configurations "
                 f"(elbow up {summary['goal_branches']['elbow_up']}, down {summary['goal_branches']['elbow_down']}), "
                 f"the start side's tip came within {summary['closest_tip_distance']:.3f} m of the goal")
    return PlanResult(Status.UNKNOWN, arm.joint_names, unknown_reason=reason, tried=tried,
                      message=f"unknown: no verified trajectory and no proof ({stages}; {undecided})")


def closest(arm: Arm, query: Query, stages) -> dict:
    """What stayed undecided at a level: per stage built, how far its set is from the goal (m)
    and the remaining reach a proof must exceed (plus the tolerance)."""
    lengths, goal = arm.link_lengths, query.goal
    certifiable = [s for s in stages if s.certifiable]
    return {"stage_distances": [round(s.distance_to(goal), 4) for s in certifiable],
            "remaining_reaches": [round(float(sum(lengths[s.stage:])), 4) for s in certifiable]}


def tried_line(entry: dict) -> str:
    """One level's entry of ``tried`` as a line of the ``unknown`` message."""
    if "base_grid" not in entry:
        return entry["outcome"]   # a step of the search, not of a resolution
    level = (f"refined to depth {entry['refined_depth']} where uncertain: " if "refined_depth" in entry else
             f"level {entry['level']}: " if "level" in entry else "")
    line = (f"{level}grid {entry['base_grid']}, cell {entry['lattice_cell']:g} m, fiber {entry['fiber_samples']}, "
            f"step {entry['search_step']:g} m: {entry['outcome']}")
    if entry.get("stage_distances"):
        count = len(entry["stage_distances"])
        line += (f", undecided: R_1R..R_{count}R lie "
                 + ", ".join(f"{d:.3f}" for d in entry["stage_distances"]) + " m from the goal, a proof needs more than "
                 + ", ".join(f"{r:.3f}" for r in entry["remaining_reaches"]) + " m (+ the tolerance)")
    return line
